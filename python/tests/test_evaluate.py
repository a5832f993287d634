"""pathsearch.evaluate against the bench-suite binary, and its own rules."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path
from typing import Any, Dict

import numpy as np
import pytest

import pathsearch

FIELDS = ["success_mean", "success_std", "success_iqm", "success_iqm_lo", "success_iqm_hi",
          "steps_mean", "steps_all_mean", "starts"]
STATIC_SETS = ["standard", "corner", "above", "below"]


def bench_suite(bins: Dict[str, Path], out: Path, agent: str, seeds: str, testset: Path) -> Dict[str, Any]:
    """The per-set summary of ``bench-suite run``, with each set's per-seed
    scores (from the seed files) under ``per_seed``."""
    subprocess.run(
        [str(bins["bench-suite"]), "run", "--agent", agent, "--seeds", seeds, "--testset", str(testset),
         "--out", str(out), "--quiet", "--threads", "2"],
        check=True, capture_output=True,
    )
    sets = json.loads((out / "summary.json").read_text())["sets"]
    files = sorted((out / "seeds").glob("*.json"), key=lambda f: int(f.stem))
    for name, summary in sets.items():
        summary["per_seed"] = [json.loads(f.read_text())["final_scores"][name] for f in files]
    return sets


def same_summary(got: Dict[str, Any], want: Dict[str, Any], what: Any) -> None:
    """Per-seed scores to the bit; the summary to 1e-12 (bench-suite computes
    it from its seed files read back by serde_json, whose default float parser
    may be one unit in the last place off; Python's json reads them exactly,
    and from those values the summary is ours to the bit)."""
    assert len(got["per_seed"]) == len(want["per_seed"])
    for g, w in zip(got["per_seed"], want["per_seed"]):
        for k in ("success", "steps_success", "steps_all", "starts"):
            assert g[k] == w[k], (what, k, g[k], w[k])
    for k in FIELDS:
        if want[k] is None or isinstance(want[k], int):
            assert got[k] == want[k], (what, k)
        else:
            assert math.isclose(got[k], want[k], rel_tol=1e-12, abs_tol=1e-15), (what, k, got[k], want[k])


@pytest.mark.parametrize("agent,seeds,extra", [
    ("follow", range(20), "one-corner"),
    ("oracle", range(2), "multi-corner"),
    ("guided", range(3), "multi-corner"),
    ("planner", range(2), "one-corner"),
    ("frontier", range(3), "multi-corner"),
    ("frontier-sweep", range(3), "multi-corner"),
    ("planner-sweep", range(2), "multi-corner"),
    ("random", range(8), "rotated"),
])
def test_reference_policies_score_as_bench_suite_run(agent: str, seeds: range, extra: str, bins: Dict[str, Path],
                                                     datasets: Path, tmp_path: Path) -> None:
    f = datasets / "sets" / f"{extra}.json"
    want = bench_suite(bins, tmp_path / agent, agent, f"{seeds.start}..{seeds.stop}", f)
    assert set(want) == set(STATIC_SETS) | {extra}
    for name in want:
        got = pathsearch.evaluate(agent, f if name == extra else name, epsilon=0.0, seed=seeds)
        assert got["set"] == name and got["seeds"] == list(seeds)
        same_summary(got, want[name], (agent, name))
    if agent == "random":  # a statistic that can differ between seeds
        assert want["standard"]["success_std"] > 0


class PythonOracle:
    """Walks a shortest route, knowing the world (through reset's info), ties to
    the first move in action order: OraclePolicy of worldgen written in Python."""

    def __init__(self, ts: pathsearch.TestSet) -> None:
        self.ts, self.dist, self.pos = ts, None, (0, 0)
        self.cache: Dict[int, np.ndarray] = {}

    def reset(self, info: Dict[str, Any]) -> None:
        w = info["world"]
        if w not in self.cache:
            self.cache[w] = self.ts.distances(w)
        self.dist, self.pos = self.cache[w], info["position"]

    def __call__(self, obs: np.ndarray) -> int:
        h, w = self.dist.shape
        best = None
        for a, (dx, dy) in enumerate([(0, -1), (0, 1), (-1, 0), (1, 0)]):
            x, y = self.pos[0] + dx, self.pos[1] + dy
            if 0 <= x < w and 0 <= y < h and (best is None or self.dist[y, x] < best[0]):
                best = (self.dist[y, x], a, (x, y))
        self.pos = best[2]
        return best[1]


def test_a_python_callable_scores_as_the_rust_policy_it_mirrors(bins: Dict[str, Path], datasets: Path,
                                                                tmp_path: Path) -> None:
    f = datasets / "sets" / "multi-corner.json"
    want = bench_suite(bins, tmp_path / "oracle", "oracle", "0..3", f)
    for name in ("corner", "multi-corner"):
        ts = pathsearch.load_testset(f if name == "multi-corner" else name)
        got = pathsearch.evaluate(PythonOracle(ts), ts, epsilon=0.0, seed=[0, 1, 2])
        same_summary(got, want[name], name)
        np.testing.assert_array_equal(got["per_seed"][0]["steps"], ts.starts["distance"])
    # with exploration it is worse, and the same on every call
    ts = pathsearch.load_testset("corner")
    a = pathsearch.evaluate(PythonOracle(ts), ts, epsilon=0.3, seed=[0, 1, 2])
    b = pathsearch.evaluate(PythonOracle(ts), ts, epsilon=0.3, seed=[2, 1, 0])
    assert a["success_mean"] < 1.0 or a["steps_all_mean"] > want["corner"]["steps_all_mean"]
    assert a["steps_all_mean"] > want["corner"]["steps_all_mean"]
    assert {k: a[k] for k in FIELDS} == {k: b[k] for k in FIELDS}


def brightest(obs: Any) -> Any:
    """A stateless policy: toward the brightest cell of the view (a batch or one)."""
    v = obs["view"] if isinstance(obs, dict) else obs
    single = v.ndim == 2
    v = v.reshape(-1, 7, 7)
    flat = v.reshape(len(v), -1)
    # the brightest cell, ties by the history's first feature to use the memory too
    k = flat.argmax(axis=1)
    dy, dx = k // 7 - 3, k % 7 - 3
    a = np.where(np.abs(dy) >= np.abs(dx), np.where(dy < 0, 0, 1), np.where(dx < 0, 2, 3))
    a = np.where((dx == 0) & (dy == 0), 0, a)
    return int(a[0]) if single else a


def test_batched_and_one_by_one_give_the_same_episodes() -> None:
    for kw in ({}, {"history": "average:4", "visit_trace": True}):
        one = pathsearch.evaluate(brightest, "below", seed=[3, 4], **kw)
        many = pathsearch.evaluate(brightest, "below", seed=[3, 4], batched=True, **kw)
        for a, b in zip(one["per_seed"], many["per_seed"]):
            np.testing.assert_array_equal(a["steps"], b["steps"])
            np.testing.assert_array_equal(a["outcomes"], b["outcomes"])
        assert one["success_mean"] == many["success_mean"] > 0


def test_the_policy_sees_the_observation_the_env_gives() -> None:
    seen = []

    def policy(obs: Any) -> int:
        seen.append(obs)
        return 3

    pathsearch.evaluate(policy, "standard", epsilon=0.0, history="last:2", visit_trace=True, max_steps=3)
    ts = pathsearch.load_testset("standard")
    env = pathsearch.PathSearchEnv("static", history="last:2", visit_trace=True, max_steps=3)
    obs, _ = env.reset(seed=0, options={"start": (int(ts.starts[0]["x"]), int(ts.starts[0]["y"]))})
    for k in ("view", "history", "trace"):
        np.testing.assert_array_equal(seen[0][k], obs[k])
    obs, *_ = env.step(3)
    for k in ("view", "history", "trace"):
        np.testing.assert_array_equal(seen[1][k], obs[k])


def test_one_policy_per_seed_and_the_summary_over_seeds() -> None:
    always = [lambda o, a=a: a for a in range(4)]
    r = pathsearch.evaluate(always, "standard", epsilon=0.0, seed=10)
    assert r["seeds"] == [10, 11, 12, 13]
    succ = [p["success"] for p in r["per_seed"]]
    assert r["success_mean"] == pytest.approx(np.mean(succ))
    assert r["success_std"] == pytest.approx(np.std(succ))
    assert r["success_iqm_lo"] <= r["success_iqm"] <= r["success_iqm_hi"]
    assert r["starts"] == 33 and len(r["per_seed"][0]["successes"]) == 33
