"""The seen map (``seen_map=``, ``agent::SeenMapConfig``) in the observation.

Its values come from ``agent::ActionHistory``; here they are checked against
``agent::ActionHistory`` driven directly (``_core.rust_episode``) and against
what the map means, rebuilt from the views and positions the environment gave:
every cell seen in the episode holds the value last seen there, in a window
centred on the agent, channels in the order pixels, seen, visits."""

from __future__ import annotations

from typing import Any, Dict, List, Tuple

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import pathsearch
from pathsearch import _core
from pathsearch._options import env_options

CHANNELS = ("pixels", "seen", "visits")


def channels(config: Dict[str, Any]) -> List[str]:
    return [c for c in CHANNELS if config.get(c, True)]


class Oracle:
    """The seen map rebuilt from the environment's views and positions (absolute
    positions: the agent's dead reckoning is exact, since a move never fails)."""

    def __init__(self, config: Dict[str, Any], view: int) -> None:
        self.size = config.get("size", 15)
        self.channels = channels(config)
        self.view = view
        self.values: Dict[Tuple[int, int], float] = {}
        self.visited: set = set()

    def reset(self) -> None:
        self.values.clear()
        self.visited.clear()

    def see(self, pos: Tuple[int, int], view: np.ndarray) -> None:
        r = self.view // 2
        self.visited.add(pos)
        for row in range(self.view):
            for col in range(self.view):
                self.values[(pos[0] - r + col, pos[1] - r + row)] = float(view[row, col])

    def window(self, pos: Tuple[int, int]) -> np.ndarray:
        r = self.size // 2
        out = np.zeros((len(self.channels), self.size, self.size), np.float32)
        for row in range(self.size):
            for col in range(self.size):
                at = (pos[0] - r + col, pos[1] - r + row)
                value = {
                    "pixels": self.values.get(at, 0.0),
                    "seen": float(at in self.values),
                    "visits": float(at in self.visited),
                }
                for k, c in enumerate(self.channels):
                    out[k, row, col] = value[c]
        return out


def test_after_reset_only_the_start_view_is_seen_and_its_pixels_are_the_view() -> None:
    env = pathsearch.PathSearchEnv("static", seen_map={"size": 15})
    # (15, 30): the path's column of Fig. 1, so the view holds path pixels
    obs, _ = env.reset(seed=0, options={"start": (15, 30)})
    m = obs["seen_map"]
    assert m.shape == (3, 15, 15) and m.dtype == np.float32
    pixels, seen, visits = m
    block = np.zeros((15, 15), bool)
    block[4:11, 4:11] = True  # the 7 x 7 view around the centre (7, 7)
    np.testing.assert_array_equal(seen, block.astype(np.float32))
    np.testing.assert_array_equal(pixels[4:11, 4:11], obs["view"])
    assert (pixels[~block] == 0).all()
    assert obs["view"].max() > 0, "the view should show some of the path"
    want_visits = np.zeros((15, 15), np.float32)
    want_visits[7, 7] = 1
    np.testing.assert_array_equal(visits, want_visits)


def test_a_step_right_shifts_the_map_one_cell_and_keeps_what_was_seen() -> None:
    env = pathsearch.PathSearchEnv("static", seen_map={"size": 15})
    before, _ = env.reset(seed=0, options={"start": (12, 30)})
    after, *_ = env.step(3)  # right
    (p0, s0, v0), (p1, s1, v1) = before["seen_map"], after["seen_map"]
    # egocentric: the cell at column c + 1 before is at column c now
    assert (s1[:, :-1] >= s0[:, 1:]).all()
    kept = s0[:, 1:] == 1
    np.testing.assert_array_equal(p1[:, :-1][kept], p0[:, 1:][kept])
    assert p0[:, 1:][kept].max() > 0, "the kept cells should hold path pixels"
    # one new column of the view (column 7 + 3 = 10 of the window) is seen now
    assert s1.sum() == s0.sum() + 7
    assert s1[4:11, 4:11].all() and s1[4:11, 3].all() and not s1[:, 11:].any()
    np.testing.assert_array_equal(p1[4:11, 4:11], after["view"])
    # visits: the start, now one cell left of the agent, and the agent's cell
    assert v1[7, 6] == 1 and v1[7, 7] == 1 and v1.sum() == 2


WALKS = [
    # far right and back: cells leave the window and the map's start grid (64
    # cells), then come back with their pixels
    ({"size": 15}, "static", 0, (8, 8), [3] * 55 + [1] * 12 + [2] * 55 + [0] * 10),
    ({"size": 9, "pixels": False}, "multi-corner", 3, None, None),
    ({"size": 21, "visits": False, "seen": False}, "one-corner", 5, None, None),
    ({"size": 11}, "rotated", 2, None, None),
]


@pytest.mark.parametrize("config,kind,seed,start,actions", WALKS, ids=lambda x: str(x)[:40])
def test_seen_map_is_every_view_of_the_episode_around_the_agent(
    config: Dict[str, Any], kind: str, seed: int, start: Any, actions: Any
) -> None:
    extra: Dict[str, Any] = {"view": 5} if config["size"] == 9 else {}
    env = pathsearch.PathSearchEnv(kind, world_seed=seed, seen_map=config, start_rule="uniform", **extra)
    oracle = Oracle(config, env.rules["view"])
    rng = np.random.default_rng(seed)
    steps = 0
    for ep in range(3):
        obs, info = env.reset(seed=ep, options={"start": start} if start else None)
        oracle.reset()
        oracle.see(info["position"], obs["view"])
        np.testing.assert_array_equal(obs["seen_map"], oracle.window(info["position"]))
        acts = actions if actions is not None else rng.integers(0, 4, 300).tolist()
        for a in acts:
            obs, _, term, trunc, info = env.step(a)
            oracle.see(info["position"], obs["view"])
            np.testing.assert_array_equal(obs["seen_map"], oracle.window(info["position"]), f"step {steps}")
            steps += 1
            if term or trunc:
                break
    assert steps > 100


@pytest.mark.parametrize("config", [{"size": 9}, {"size": 15, "pixels": True, "seen": True, "visits": False}])
def test_seen_map_equals_agent_action_history_stepped_directly(config: Dict[str, Any]) -> None:
    # with the history and the trace before it in the Rust features: the offsets
    kw = {"history": "last:2", "visit_trace": True, "seen_map": config}
    env = pathsearch.PathSearchEnv("multi-corner", world_seed=4, start_rule="uniform", **kw)
    opts = env_options("multi-corner", world_seed=4, **kw)
    rng = np.random.default_rng(1)
    n = len(channels(config)) * config["size"] ** 2
    for ep in range(3):
        obs, info = env.reset(seed=ep)
        actions = rng.integers(0, 4, 200).tolist()
        want = _core.rust_episode(opts, info["position"], actions)

        def memory(o: Dict[str, np.ndarray]) -> List[float]:
            return [float(v) for k in ("history", "trace", "seen_map") for v in o[k].reshape(-1)]

        assert len(want["memory"][0]) == 8 + 49 + n
        assert memory(obs) == want["memory"][0]
        for t, a in enumerate(actions[: len(want["rewards"])]):
            obs, *_ = env.step(a)
            assert memory(obs) == want["memory"][t + 1], f"step {t}"


def test_spaces_match_the_observations_and_check_env_passes() -> None:
    env = pathsearch.PathSearchEnv("static", seen_map={"size": 11, "seen": False})
    space = env.observation_space
    assert isinstance(space, gymnasium.spaces.Dict) and set(space.spaces) == {"view", "seen_map"}
    assert space["seen_map"] == gymnasium.spaces.Box(0.0, 1.0, (2, 11, 11), np.float32)
    obs, _ = env.reset(seed=0)
    assert obs["seen_map"].shape == (2, 11, 11) and obs["seen_map"].dtype == np.float32 and obs in space
    for a in (3, 3, 1, 2):
        obs, *_ = env.step(a)
        assert obs in space and obs["seen_map"].dtype == np.float32
    env = pathsearch.PathSearchEnv("static", history="sum", visit_trace=True, seen_map={})
    assert set(env.observation_space.spaces) == {"view", "history", "trace", "seen_map"}
    assert env.observation_space["seen_map"].shape == (3, 15, 15)
    for env_id in ("pathsearch/MultiCorner-v0", "pathsearch/Static-v0"):
        e = gymnasium.make(env_id, seen_map={"size": 9}, observation="image-max")
        check_env(e.unwrapped, skip_render_check=True)
    venv = pathsearch.VectorEnv(3, "static", seen_map={"size": 9, "visits": False})
    assert venv.single_observation_space["seen_map"].shape == (2, 9, 9)
    vobs, _ = venv.reset(seed=0)
    assert vobs["seen_map"].shape == (3, 2, 9, 9) and vobs["seen_map"].dtype == np.float32
    assert vobs in venv.observation_space


def test_vector_env_gives_the_seen_maps_of_n_single_envs() -> None:
    n, steps, seed = 4, 400, 9
    kw: Dict[str, Any] = {"num_levels": 6, "seen_map": {"size": 13}, "history": "average:2"}
    acts = np.random.default_rng(2).integers(0, 4, (steps, n))
    venv = pathsearch.VectorEnv(n, "one-corner", **kw)
    vobs, _ = venv.reset(seed=seed)
    singles = [pathsearch.PathSearchEnv("one-corner", **kw) for _ in range(n)]
    for i, e in enumerate(singles):
        obs, _ = e.reset(seed=seed + i)
        np.testing.assert_array_equal(vobs["seen_map"][i], obs["seen_map"])
    done = [False] * n
    resets = 0
    for t in range(steps):
        vobs, *_ = venv.step(acts[t])
        for i, e in enumerate(singles):
            if done[i]:
                obs, _ = e.reset()
                term = trunc = False
                resets += 1
            else:
                obs, _, term, trunc, _ = e.step(int(acts[t, i]))
            done[i] = term or trunc
            np.testing.assert_array_equal(vobs["seen_map"][i], obs["seen_map"])
            np.testing.assert_array_equal(vobs["history"][i], obs["history"])
    assert resets >= n


def test_evaluate_gives_the_policy_the_seen_map_the_env_gives() -> None:
    seen = []

    def policy(obs: Any) -> int:
        seen.append(obs)
        return 3

    cfg = {"size": 9, "visits": False}
    pathsearch.evaluate(policy, "standard", epsilon=0.0, seen_map=cfg, max_steps=3)
    ts = pathsearch.load_testset("standard")
    env = pathsearch.PathSearchEnv("static", seen_map=cfg, max_steps=3)
    obs, _ = env.reset(seed=0, options={"start": (int(ts.starts[0]["x"]), int(ts.starts[0]["y"]))})
    assert set(seen[0]) == {"view", "seen_map"}
    np.testing.assert_array_equal(seen[0]["seen_map"], obs["seen_map"])
    for t in (1, 2):
        obs, *_ = env.step(3)
        np.testing.assert_array_equal(seen[t]["seen_map"], obs["seen_map"])

    # batched: the same episodes and the same observations, row by row
    batches: List[Any] = []

    def batched(obs: Any) -> np.ndarray:
        batches.append(obs)
        return np.full(len(obs["view"]), 3)

    pathsearch.evaluate(batched, "standard", epsilon=0.0, seen_map=cfg, max_steps=3, batched=True)
    assert batches[0]["seen_map"].shape == (len(ts.starts), 2, 9, 9)
    for t in range(3):
        np.testing.assert_array_equal(batches[t]["seen_map"][0], seen[t]["seen_map"])
