"""The same seeds give the same worlds, starts and trajectories; the vector env
is N single environments."""

from __future__ import annotations

from typing import Any, List, Tuple

import numpy as np
import pytest

import pathsearch

KWARGS = [
    {"kind": "multi-corner"},
    {"kind": "one-corner", "num_levels": 20, "start_level": 3},
    {"kind": "rotated", "num_levels": 8, "history": "average:4", "visit_trace": True},
    {"kind": "static", "start_rule": "code-box", "out_of_bounds": "code-box", "observation": "image-max"},
]


def flat(obs: Any) -> np.ndarray:
    if isinstance(obs, dict):
        return np.concatenate([obs[k].reshape(-1) for k in sorted(obs)])
    return obs.reshape(-1)


def rollout(env: Any, seed: int, actions: List[int]) -> List[Tuple]:
    """(observation, reward, terminated, truncated, info) of every step, the
    resets included, for the action list (resetting without a seed on episode ends)."""
    obs, info = env.reset(seed=seed)
    out = [(flat(obs).tolist(), info)]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((flat(obs).tolist(), r, term, trunc, info))
        if term or trunc:
            obs, info = env.reset()
            out.append((flat(obs).tolist(), info))
    return out


@pytest.mark.parametrize("kwargs", KWARGS)
def test_same_seed_same_trajectory_other_seed_another(kwargs: dict) -> None:
    actions = np.random.default_rng(0).integers(0, 4, 3000).tolist()
    kw = dict(kwargs)
    kind = kw.pop("kind")
    a = rollout(pathsearch.PathSearchEnv(kind, **kw), 7, actions)
    b = rollout(pathsearch.PathSearchEnv(kind, **kw), 7, actions)
    assert a == b
    episodes = sum(1 for x in a if len(x) == 2)
    assert episodes >= 5, "the actions should span several episodes"
    c = rollout(pathsearch.PathSearchEnv(kind, **kw), 8, actions)
    assert a != c


def test_reset_with_a_seed_restarts_the_stream() -> None:
    env = pathsearch.PathSearchEnv("multi-corner")
    first = [env.reset(seed=11)[1]] + [env.reset()[1] for _ in range(5)]
    again = [env.reset(seed=11)[1]] + [env.reset()[1] for _ in range(5)]
    assert first == again
    assert len({i["world_seed"] for i in first}) == 6  # a new world every episode


def test_unseeded_first_reset_is_seeded_from_the_np_random_of_gymnasium() -> None:
    env = pathsearch.PathSearchEnv("multi-corner")
    env.np_random = np.random.default_rng(123)  # what reset(seed=None) draws from
    _, a = env.reset()
    env2 = pathsearch.PathSearchEnv("multi-corner")
    env2.np_random = np.random.default_rng(123)
    _, b = env2.reset()
    assert a == b


@pytest.mark.parametrize("kwargs", KWARGS)
def test_vector_env_i_equals_the_single_env_seeded_seed_plus_i(kwargs: dict) -> None:
    n, steps, seed = 5, 800, 40
    kw = dict(kwargs)
    kind = kw.pop("kind")
    acts = np.random.default_rng(1).integers(0, 4, (steps, n))
    venv = pathsearch.VectorEnv(n, kind, **kw)
    vobs, vinfo = venv.reset(seed=seed)
    singles = [pathsearch.PathSearchEnv(kind, **kw) for _ in range(n)]
    sres = [e.reset(seed=seed + i) for i, e in enumerate(singles)]
    done = [False] * n

    def row(batch: Any, i: int) -> np.ndarray:
        if isinstance(batch, dict):
            return np.concatenate([batch[k][i].reshape(-1) for k in sorted(batch)])
        return batch[i].reshape(-1)

    for i in range(n):
        np.testing.assert_array_equal(row(vobs, i), flat(sres[i][0]))
        assert tuple(vinfo["position"][i]) == sres[i][1]["position"]
    resets = 0
    for t in range(steps):
        vobs, vr, vterm, vtrunc, vinfo = venv.step(acts[t])
        for i, e in enumerate(singles):
            if done[i]:  # next-step autoreset: the action is ignored
                obs, info = e.reset()
                r, term, trunc = 0.0, False, False
                resets += 1
            else:
                obs, r, term, trunc, info = e.step(int(acts[t, i]))
            done[i] = term or trunc
            np.testing.assert_array_equal(row(vobs, i), flat(obs))
            assert (vr[i], vterm[i], vtrunc[i]) == (r, term, trunc)
            assert tuple(vinfo["position"][i]) == info["position"]
            assert vinfo["distance"][i] == info["distance"]
            assert pathsearch.OUTCOMES[vinfo["outcome"][i]] == info["outcome"]
            assert vinfo["world_seed"][i] == info["world_seed"]
    assert resets >= n


def test_vector_reset_with_a_list_of_seeds() -> None:
    venv = pathsearch.VectorEnv(3, "multi-corner")
    _, a = venv.reset(seed=[5, 9, 2])
    singles = [pathsearch.PathSearchEnv("multi-corner").reset(seed=s)[1] for s in (5, 9, 2)]
    assert [tuple(p) for p in a["position"]] == [s["position"] for s in singles]
    assert list(a["world_seed"]) == [s["world_seed"] for s in singles]
