"""The environments against the Rust code: worlds byte for byte against the
``worldgen`` binary and the checked-in datasets, steps against
``worldgen::task::Env`` called directly, starts against ``agent::train``."""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path
from typing import Any, Dict, List

import numpy as np
import pytest

import pathsearch
from pathsearch import _core
from pathsearch._options import env_options

TEST = pathsearch.TEST_SEED_BASE

WORLD_CASES: List[Dict[str, Any]] = (
    [{"kind": "static", "seed": 0}, {"kind": "static", "seed": 99}]
    + [{"kind": "one-corner", "seed": s} for s in (0, 1, 2, TEST + 5)]
    + [{"kind": "rotated", "seed": s} for s in range(8)]
    + [{"kind": "rotated", "seed": s, "any_angle": True} for s in (1, 2, 3)]
    + [{"kind": "multi-corner", "seed": s} for s in (0, 1, 2, 3, 2**62)]
    + [{"kind": "multi-corner", "seed": 5, "corners": (4, 8)}]
    + [{"kind": "multi-corner", "seed": s, "generator": "code"} for s in (0, 7)]
    + [{"kind": "one-corner", "seed": 4, "target": "line"}]
    + [{"kind": "multi-corner", "seed": 6, "size": (90, 60)}]
)


def cli_args(case: Dict[str, Any]) -> List[str]:
    args = ["--kind", case["kind"], "--seed", str(case["seed"])]
    if case.get("any_angle"):
        args.append("--any-angle")
    if "corners" in case:
        args += ["--corners", "{}..{}".format(*case["corners"])]
    if "generator" in case:
        args += ["--generator", case["generator"]]
    if "target" in case:
        args += ["--target", case["target"]]
    if "size" in case:
        args += ["--size", "{}x{}".format(*case["size"])]
    return args


def params(case: Dict[str, Any]) -> Dict[str, Any]:
    return {k: v for k, v in case.items() if k not in ("kind", "seed")}


@pytest.mark.parametrize("case", WORLD_CASES, ids=lambda c: " ".join(cli_args(c)))
def test_worlds_are_byte_identical_to_the_worldgen_binary(case: Dict[str, Any], bins: Dict[str, Path], tmp_path: Path) -> None:
    png = subprocess.run([str(bins["worldgen"])] + cli_args(case), capture_output=True, check=True).stdout
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert pathsearch.world_png(case["kind"], case["seed"], **params(case)) == png
    f = tmp_path / "w.png"
    f.write_bytes(png)
    levels = pathsearch.load_world(f)
    np.testing.assert_array_equal(pathsearch.generate_world(case["kind"], case["seed"], **params(case)), levels)
    # the environment plays that very world
    env = pathsearch.PathSearchEnv(case["kind"], world_seed=case["seed"], start_rule="uniform", **params(case))
    np.testing.assert_array_equal(env.world, levels)
    np.testing.assert_array_equal(pathsearch.PathSearchEnv("static", world_file=f).world, levels)


def test_every_checked_in_dataset_world_is_regenerated_byte_for_byte(datasets: Path) -> None:
    manifest = json.loads((datasets / "manifest.json").read_text())
    assert len(manifest["worlds"]) >= 100
    for w in manifest["worlds"]:
        spec = dict(w["spec"])
        kind, seed = spec.pop("kind"), spec.pop("seed")
        kw: Dict[str, Any] = {}
        if (spec.pop("width"), spec.pop("height")) != (70, 70):
            raise AssertionError("unexpected size")
        if "corners" in spec:
            c = spec.pop("corners")
            kw["corners"] = (c["min"], c["max"])
        for k in ("any_angle", "generator", "target"):
            if k in spec:
                kw[k] = spec.pop(k)
        assert not spec, spec
        png = pathsearch.world_png(kind, seed, **kw)
        assert hashlib.sha256(png).hexdigest() == w["sha256"]
        np.testing.assert_array_equal(pathsearch.load_world(datasets / w["file"]), pathsearch.generate_world(kind, seed, **kw))


RULES: List[Dict[str, Any]] = [
    {},
    {"out_of_bounds": "code-box", "observation": "image-max", "shaping": {"on_path": 0.1, "view_sum": 0.01, "failure": -1.0}},
    {"view": 5, "history": "last:3", "visit_trace": True, "target_reward": 2.5},
    {"history": "average:4", "max_steps": 60},
    {"history": "normed-sum", "visit_trace": True, "observation": "image-max"},
    {"history": "sum", "view": 9},
]


@pytest.mark.parametrize("rules", RULES, ids=lambda r: json.dumps(r, sort_keys=True))
@pytest.mark.parametrize("kind,seed", [("static", 0), ("multi-corner", 3), ("one-corner", TEST + 2), ("rotated", 5)])
def test_steps_equal_worldgen_task_env(kind: str, seed: int, rules: Dict[str, Any]) -> None:
    rules = dict(rules)
    history = rules.pop("history", "none")
    trace = rules.pop("visit_trace", False)
    max_steps = rules.pop("max_steps", 500)
    env = pathsearch.PathSearchEnv(
        kind, world_seed=seed, history=history, visit_trace=trace, max_steps=max_steps, start_rule="uniform", **rules
    )
    opts = env_options(kind, world_seed=seed, history=history, visit_trace=trace, max_steps=max_steps, rules=rules)
    rng = np.random.default_rng(seed % 1000)
    episodes = 0
    for ep in range(6):
        obs, info = env.reset(seed=ep)
        start = info["position"]
        actions = rng.integers(0, 4, 600).tolist()
        want = _core.rust_episode(opts, start, actions)

        def flat_memory(o: Any) -> List[float]:
            if not isinstance(o, dict):
                return []
            return [float(v) for k in ("history", "trace") if k in o for v in o[k].reshape(-1)]

        def view(o: Any) -> List[float]:
            return (o["view"] if isinstance(o, dict) else o).reshape(-1).tolist()

        assert view(obs) == want["views"][0]
        assert flat_memory(obs) == want["memory"][0]
        for t, a in enumerate(actions[: len(want["rewards"])]):
            obs, r, term, trunc, info = env.step(a)
            assert view(obs) == want["views"][t + 1], f"step {t}"
            assert flat_memory(obs) == want["memory"][t + 1]
            assert r == want["rewards"][t]
            assert (term, trunc) == (want["terminated"][t], want["truncated"][t])
            assert info["outcome"] == want["outcomes"][t]
            assert info["position"] == want["positions"][t]
        assert term or trunc
        episodes += 1
    assert episodes == 6


START_CASES: List[Dict[str, Any]] = [
    {"kind": "static"},
    {"kind": "static", "start_rule": "code-box"},
    {"kind": "static", "start_rule": "uniform", "view": 5},
    {"kind": "one-corner", "num_levels": 5, "start_level": 2},
    {"kind": "rotated", "num_levels": 8, "start_rule": "uniform"},
    {"kind": "multi-corner"},
    {"kind": "multi-corner", "world_seed": TEST + 3, "expansion_episodes": 4},
    {"kind": "one-corner", "num_levels": 1, "start_level": 40},
]


@pytest.mark.parametrize("case", START_CASES, ids=lambda c: json.dumps(c, sort_keys=True))
def test_worlds_and_starts_are_those_of_agent_train(case: Dict[str, Any]) -> None:
    case = dict(case)
    kind = case.pop("kind")
    top = {k: case.pop(k) for k in ("num_levels", "start_level", "world_seed", "expansion_episodes") if k in case}
    env = pathsearch.PathSearchEnv(kind, **top, **case)
    opts = env_options(kind, **top, rules=case)
    for seed in (0, 17):
        want = _core.rust_train_starts(opts, seed, 12)
        got = []
        _, info = env.reset(seed=seed)
        got.append((info["world_seed"], *info["position"]))
        for _ in range(11):
            _, info = env.reset()
            got.append((info["world_seed"], *info["position"]))
        assert got == [tuple(w) for w in want]
    assert len({g[1:] for g in got}) > 1
