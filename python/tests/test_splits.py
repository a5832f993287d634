"""Procgen-style splits: training levels never meet the held-out test seeds."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

import pathsearch

TEST = pathsearch.TEST_SEED_BASE


def seeds_seen(env: pathsearch.PathSearchEnv, episodes: int, seed: int = 0) -> list:
    _, info = env.reset(seed=seed)
    seen = [info["world_seed"]]
    for _ in range(episodes - 1):
        seen.append(env.reset()[1]["world_seed"])
    return seen


def test_num_levels_draws_only_its_levels_and_all_of_them() -> None:
    env = pathsearch.PathSearchEnv("one-corner", num_levels=10, start_level=1000)
    seen = seeds_seen(env, 400)
    assert set(seen) == set(range(1000, 1010))


def test_fresh_worlds_are_training_seeds_and_new_every_episode() -> None:
    for seed in (0, 1, 2**32 - 1, 2**64 - 1):
        seen = seeds_seen(pathsearch.PathSearchEnv("multi-corner"), 50, seed)
        assert all(s < TEST for s in seen)
        assert len(set(seen)) == 50
        # bench-suite's fresh worlds: episode e of seed s plays (s << 32 | e) & (2^63 - 1)
        assert seen == [((seed << 32) | e) & (TEST - 1) for e in range(50)]


def test_levels_reaching_the_held_out_seeds_are_refused() -> None:
    for kw in (
        {"start_level": TEST, "num_levels": 1},
        {"start_level": TEST - 5, "num_levels": 10},
        {"start_level": 2**64 - 1, "num_levels": 1},
    ):
        with pytest.raises(ValueError, match="held-out"):
            pathsearch.PathSearchEnv("multi-corner", **kw)
    # the last training seed is fine
    env = pathsearch.PathSearchEnv("multi-corner", start_level=TEST - 3, num_levels=3)
    assert set(seeds_seen(env, 60)) == {TEST - 3, TEST - 2, TEST - 1}


@pytest.mark.parametrize("kind", ["one-corner", "multi-corner"])
def test_training_worlds_share_no_picture_with_the_held_out_set(kind: str, datasets: Path) -> None:
    held_out = {w["sha256"] for w in json.loads((datasets / "sets" / f"{kind}.json").read_text())["worlds"]}
    assert len(held_out) == 100
    seen = set(seeds_seen(pathsearch.PathSearchEnv(kind, num_levels=300), 1500))
    seen |= set(seeds_seen(pathsearch.PathSearchEnv(kind), 300, seed=5))
    assert len(seen) > 450
    shas = {hashlib.sha256(pathsearch.world_png(kind, s)).hexdigest() for s in seen}
    assert not shas & held_out
    # and the check can fail: the held-out seeds themselves are in the set
    assert hashlib.sha256(pathsearch.world_png(kind, TEST)).hexdigest() in held_out


def test_a_held_out_world_is_reachable_only_by_naming_it() -> None:
    env = pathsearch.PathSearchEnv("multi-corner", world_seed=TEST + 7)
    assert seeds_seen(env, 3) == [TEST + 7] * 3
