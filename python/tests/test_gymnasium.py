"""Gymnasium's own checks and the API contract of the environments."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import pathsearch


@pytest.mark.parametrize("env_id", list(pathsearch.IDS))
def test_check_env_passes_on_every_id_without_warnings(env_id: str) -> None:
    for kwargs in ({}, {"history": "average:4", "visit_trace": True}):
        env = gymnasium.make(env_id, **kwargs)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped, skip_render_check=True)
        assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("mode", ["rgb_array", "ansi"])
def test_render_modes_pass_check_env(mode: str) -> None:
    env = gymnasium.make("pathsearch/MultiCorner-v0", render_mode=mode)
    check_env(env.unwrapped)
    env.reset(seed=3)
    frame = env.render()
    x, y = env.unwrapped.position
    if mode == "rgb_array":
        assert frame.dtype == np.uint8 and frame.shape == (280, 280, 3)
        assert tuple(frame[y * 4 + 1, x * 4 + 1]) == (230, 30, 30)  # the agent
    else:
        rows = frame.splitlines()
        assert len(rows) == 70 and all(len(r) == 70 for r in rows)
        assert rows[y][x] == "A" and frame.count("A") == 1


def test_ids_are_registered_with_the_documented_kwargs() -> None:
    assert set(pathsearch.IDS) == {
        "pathsearch/Static-v0",
        "pathsearch/OneCorner-v0",
        "pathsearch/Rotated-v0",
        "pathsearch/RotatedAnyAngle-v0",
        "pathsearch/MultiCorner-v0",
    }
    env = gymnasium.make("pathsearch/RotatedAnyAngle-v0")
    assert env.unwrapped.options["kind"] == "rotated" and env.unwrapped.options["any_angle"]
    assert env.spec.max_episode_steps is None  # the env truncates itself


def test_spaces_box_or_dict_and_discrete_4() -> None:
    env = pathsearch.PathSearchEnv("static")
    assert env.observation_space == gymnasium.spaces.Box(0.0, 1.0, (7, 7), np.float32)
    assert env.action_space == gymnasium.spaces.Discrete(4)
    env = pathsearch.PathSearchEnv("static", history="last:3", visit_trace=True, view=5)
    space = env.observation_space
    assert isinstance(space, gymnasium.spaces.Dict)
    assert space["view"].shape == (5, 5) and space["history"].shape == (12,) and space["trace"].shape == (5, 5)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"view", "history", "trace"} and obs in space
    env = pathsearch.PathSearchEnv("static", history="sum")
    assert set(env.observation_space.spaces) == {"view", "history"}


def test_actions_move_in_the_rust_order_up_down_left_right() -> None:
    env = pathsearch.PathSearchEnv("static")
    for a, (dx, dy) in enumerate([(0, -1), (0, 1), (-1, 0), (1, 0)]):
        _, info = env.reset(seed=0, options={"start": (30, 30)})
        assert info["position"] == (30, 30)
        *_, info = env.step(a)
        assert info["position"] == (30 + dx, 30 + dy)


def test_reward_one_and_terminated_at_the_target_out_of_bounds_terminates_max_steps_truncates() -> None:
    env = pathsearch.PathSearchEnv("static")
    # Fig. 1: the target plus is centred on (15, 37); its lower arm is (15, 38)
    env.reset(seed=0, options={"start": (15, 40)})
    assert env.step(0)[1:4] == (0.0, False, False)
    obs, r, term, trunc, info = env.step(0)
    assert (r, term, trunc, info["outcome"], info["distance"]) == (1.0, True, False, "target", 0)
    env.reset(seed=0, options={"start": (0, 5)})
    _, r, term, trunc, info = env.step(2)
    assert (r, term, trunc, info["outcome"], info["distance"]) == (0.0, True, False, "out-of-bounds", -1)
    env = pathsearch.PathSearchEnv("static", max_steps=3)
    env.reset(seed=0, options={"start": (30, 30)})
    flags = [env.step(a)[2:4] for a in (2, 3, 2)]
    assert flags == [(False, False), (False, False), (False, True)]


def test_info_has_world_seed_position_distance_outcome() -> None:
    env = gymnasium.make("pathsearch/OneCorner-v0", num_levels=5, start_level=10)
    _, info = env.reset(seed=1)
    assert set(info) == {"world_seed", "position", "distance", "outcome"}
    assert 10 <= info["world_seed"] < 15 and info["outcome"] == "running"
    assert isinstance(info["position"], tuple) and info["distance"] > 0
    world = env.unwrapped.world
    assert world.shape == (70, 70) and world.dtype == np.uint8
    d = pathsearch.PathSearchEnv("one-corner", world_seed=info["world_seed"]).world
    np.testing.assert_array_equal(world, d)


def test_make_vec_builds_the_rust_vector_env() -> None:
    envs = gymnasium.make_vec("pathsearch/MultiCorner-v0", num_envs=3, num_levels=7)
    assert isinstance(envs, pathsearch.VectorEnv)
    assert envs.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    obs, infos = envs.reset(seed=0)
    assert obs.shape == (3, 7, 7) and obs in envs.observation_space
    assert envs.action_space == gymnasium.spaces.MultiDiscrete([4, 4, 4])
    obs, rew, term, trunc, infos = envs.step(np.array([0, 1, 2]))
    assert rew.shape == term.shape == trunc.shape == (3,)
    assert infos["position"].shape == (3, 2) and infos["_position"].all()
    assert (infos["world_seed"] < 7).all()


def test_vector_dict_observations_batch() -> None:
    envs = pathsearch.VectorEnv(4, "static", history="average:4", visit_trace=True)
    obs, _ = envs.reset(seed=5)
    assert obs["view"].shape == (4, 7, 7) and obs["history"].shape == (4, 16) and obs["trace"].shape == (4, 7, 7)
    assert obs in envs.observation_space
    # before the first move the trace marks the start cell only, the history is empty
    assert (obs["trace"].sum(axis=(1, 2)) == 1).all() and not obs["history"].any()


def test_every_task_rule_of_the_rust_config_is_a_keyword() -> None:
    import json

    defaults = json.loads(pathsearch._core.default_rules())
    assert set(defaults) == set(pathsearch.RULES) | {"max_steps"}
    assert pathsearch.PathSearchEnv("static").rules == defaults
    rules = {
        "view": 5,
        "max_steps": 77,
        "target_reward": 2.0,
        "shaping": {"on_path": 0.25, "view_sum": 0.5, "failure": -1.0},
        "out_of_bounds": "code-box",
        "start_rule": "code-box",
        "observation": "image-max",
    }
    assert pathsearch.PathSearchEnv("static", **rules).rules == rules
