"""The numpy reference (benches/peers/numpy_env.py) gives the same trajectories
as pathsearch on the same worlds, starts and actions."""

from __future__ import annotations

import json
from typing import Any, Dict

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from numpy_env import NumpyPathEnv

import pathsearch

CONFIGS = [
    {},
    {"history": "average:4"},
    {"history": "last:3", "visit_trace": True, "view": 5},
    {"history": "sum", "observation": "image-max", "out_of_bounds": "code-box"},
    {"history": "normed-sum", "max_steps": 40, "target_reward": 3.0},
    {"shaping": {"on_path": 0.05, "view_sum": 0.003, "failure": -0.5, "step": -0.002}, "observation": "image-max"},
]


def same(a: Any, b: Any) -> None:
    if isinstance(a, dict):
        assert set(a) == set(b)
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
            assert a[k].dtype == b[k].dtype == np.float32
    else:
        np.testing.assert_array_equal(a, b)
        assert a.dtype == b.dtype == np.float32


@pytest.mark.parametrize("config", CONFIGS, ids=lambda c: json.dumps(c, sort_keys=True))
@pytest.mark.parametrize("kind,seed", [("static", 0), ("multi-corner", 11), ("rotated", 3), ("one-corner", 2)])
def test_numpy_reference_matches_pathsearch_step_for_step(kind: str, seed: int, config: Dict[str, Any]) -> None:
    world = pathsearch.generate_world(kind, seed)
    ref = NumpyPathEnv(world, **config)
    env = pathsearch.PathSearchEnv(kind, world_seed=seed, start_rule="uniform", **config)
    assert env.observation_space == ref.observation_space
    rng = np.random.default_rng(seed)
    steps = 0
    for ep in range(8):
        obs, info = env.reset(seed=ep)
        robs, rinfo = ref.reset(options={"start": info["position"]})
        same(obs, robs)
        while True:
            a = int(rng.integers(4))
            obs, r, term, trunc, info = env.step(a)
            robs, rr, rterm, rtrunc, rinfo = ref.step(a)
            steps += 1
            same(obs, robs)
            assert (r, term, trunc) == (rr, rterm, rtrunc)
            assert (info["position"], info["outcome"]) == (rinfo["position"], rinfo["outcome"])
            if term or trunc:
                break
    assert steps > 100


def test_numpy_reference_valid_starts_are_the_rust_start_rule() -> None:
    world = pathsearch.generate_world("multi-corner", 4)
    ref = NumpyPathEnv(world)
    rust = pathsearch.PathSearchEnv("multi-corner", world_seed=4, start_rule="uniform")
    drawn = {rust.reset(seed=s)[1]["position"] for s in range(3000)}
    mine = {tuple(int(c) for c in p) for p in ref.starts}
    assert drawn <= mine and len(drawn) > 0.9 * len(mine)


def test_numpy_reference_passes_check_env() -> None:
    check_env(NumpyPathEnv(pathsearch.generate_world("static", 0), history="average:4"), skip_render_check=True)
