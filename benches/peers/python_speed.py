#!/usr/bin/env python3
"""Environment steps per second of pathsearch's Python package against the
numpy reference (``numpy_env.py``), and optionally MiniGrid, in one run.

Everything runs on one core (``os.sched_setaffinity``) with random actions
drawn beforehand (so drawing them is not timed), on the static world (Fig. 1)
with starts uniform over the valid starts in both implementations
(``start_rule="uniform"``), resetting whenever an episode ends. Time is the
process's CPU time (``time.process_time``), so time the core spends on other
jobs is not counted; the runs of all environments are interleaved, round after
round, and each figure is the best of ``--repeats`` rounds.

    python benches/peers/python_speed.py [--out FILE.json] [--core 0]

Needs numpy, gymnasium and pathsearch (``pip install ./python``); MiniGrid is
measured when ``import minigrid`` works.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from typing import Any, Callable, Dict, List, Tuple

import gymnasium
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from numpy_env import NumpyPathEnv  # noqa: E402

import pathsearch  # noqa: E402


def run_single(env: Any, actions: List[int]) -> float:
    """CPU seconds to take ``len(actions)`` steps in ``env``, resetting on episode ends."""
    env.reset(seed=0)
    step, reset = env.step, env.reset
    t0 = time.process_time()
    for a in actions:
        _, _, term, trunc, _ = step(a)
        if term or trunc:
            reset()
    return time.process_time() - t0


def run_vector(env: Any, actions: np.ndarray) -> float:
    """CPU seconds to take ``actions.shape[0]`` vector steps (autoreset inside)."""
    env.reset(seed=0)
    step = env.step
    t0 = time.process_time()
    for a in actions:
        step(a)
    return time.process_time() - t0


def machine() -> Dict[str, Any]:
    """CPU model, cores, load and versions."""
    model = platform.processor() or "unknown"
    flags = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name") and model in ("unknown", "", "x86_64"):
                    model = line.split(":", 1)[1].strip()
                if line.startswith("flags"):
                    flags = line
    except OSError:
        pass
    try:
        load = open("/proc/loadavg").read().split()[:3]
    except OSError:
        load = []
    return {
        "cpu": model,
        "avx512": "avx512f" in flags,
        "cores": os.cpu_count(),
        "loadavg": load,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pathsearch": pathsearch.__version__,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", help="write the figures as JSON here")
    p.add_argument("--core", type=int, default=0, help="the core to run on (default 0)")
    p.add_argument("--steps", type=int, default=100_000, help="steps per timed run of a single env")
    p.add_argument("--vector-steps", type=int, default=10_000, help="vector steps per timed run")
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--repeats", type=int, default=7, help="rounds; each figure is the best round")
    args = p.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.core})

    rng = np.random.default_rng(0)
    actions = rng.integers(0, 4, size=args.steps).tolist()
    vactions = rng.integers(0, 4, size=(args.vector_steps, args.num_envs), dtype=np.int64)
    world = pathsearch.generate_world("static", 0)
    n = args.num_envs
    cases: List[Tuple[str, Callable[[], Any], bool]] = [
        ("numpy reference, view", lambda: NumpyPathEnv(world), False),
        ("numpy reference, view + average:4", lambda: NumpyPathEnv(world, history="average:4"), False),
        ("pathsearch PathSearchEnv, view", lambda: pathsearch.PathSearchEnv("static", start_rule="uniform"), False),
        (
            "pathsearch PathSearchEnv, view + average:4",
            lambda: pathsearch.PathSearchEnv("static", start_rule="uniform", history="average:4"),
            False,
        ),
        (
            "pathsearch gymnasium.make (wrappers), view",
            lambda: gymnasium.make("pathsearch/Static-v0", start_rule="uniform"),
            False,
        ),
        (f"pathsearch VectorEnv x{n}, view", lambda: pathsearch.VectorEnv(n, "static", start_rule="uniform"), True),
        (
            f"pathsearch VectorEnv x{n}, view + average:4",
            lambda: pathsearch.VectorEnv(n, "static", start_rule="uniform", history="average:4"),
            True,
        ),
    ]
    try:
        import minigrid  # noqa: F401

        cases.append(
            ("minigrid MiniGrid-Empty-8x8-v0 (gymnasium.make)", lambda: gymnasium.make("MiniGrid-Empty-8x8-v0"), False)
        )
    except ImportError:
        print("minigrid: not installed, skipped")
    envs = [(name, make(), vec) for name, make, vec in cases]
    for name, env, vec in envs:  # warm-up
        if vec:
            run_vector(env, vactions[:100])
        else:
            run_single(env, actions[:1000])
    rates: Dict[str, float] = {name: 0.0 for name, _, _ in envs}
    for _ in range(args.repeats):
        for name, env, vec in envs:
            if vec:
                rate = args.vector_steps * n / run_vector(env, vactions)
            else:
                steps = len(actions) if not name.startswith("minigrid") else len(actions) // 20
                rate = steps / run_single(env, actions[:steps])
            rates[name] = max(rates[name], rate)
    for name, rate in rates.items():
        print(f"{name:50s} {rate / 1e6:8.3f} M steps/s")

    base, base_h = rates["numpy reference, view"], rates["numpy reference, view + average:4"]
    ratios = {
        "vector_vs_numpy": rates[f"pathsearch VectorEnv x{args.num_envs}, view"] / base,
        "single_vs_numpy": rates["pathsearch PathSearchEnv, view"] / base,
        "single_make_vs_numpy": rates["pathsearch gymnasium.make (wrappers), view"] / base,
        "vector_vs_numpy_average4": rates[f"pathsearch VectorEnv x{args.num_envs}, view + average:4"] / base_h,
        "single_vs_numpy_average4": rates["pathsearch PathSearchEnv, view + average:4"] / base_h,
    }
    print()
    for k, v in ratios.items():
        print(f"{k:30s} {v:8.1f}x")
    info = machine()
    print(f"\nmachine: {info['cpu']}, {info['cores']} cores (AVX-512: {info['avx512']}), "
          f"load {' '.join(info['loadavg'])}, one core ({args.core}), Python {info['python']}, numpy {info['numpy']}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"rates": rates, "ratios": ratios, "machine": info, "args": vars(args)}, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main()
