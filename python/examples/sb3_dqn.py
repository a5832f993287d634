#!/usr/bin/env python3
"""Stable-Baselines3's DQN on ``pathsearch/Static-v0``, scored with
``pathsearch.evaluate`` on the report's test sets of the static world.

    pip install ./python stable-baselines3
    python python/examples/sb3_dqn.py            # about 100 000 steps, a few minutes on one core

The network and the main hyperparameters follow the report's agent (Table IV):
one hidden layer of 64, discount 0.95, batch 32, a replay of 100 000, a
target copy every 250 learning steps, epsilon from 1 to 0.1 over the first half
of training, the action history ``average:4`` in the observation (a ``Dict``
observation, so ``MultiInputPolicy``). SB3's DQN differs from ours in its
optimiser (Adam), its uniform replay and its loss (Huber), so its scores are
SB3's, not the report's. The scores are the bench-suite's: each evaluation
seed plays every start of the set once with epsilon 0.1; the table gives the
mean and population std over seeds and the IQM with its 95% bootstrap
interval.
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np
import torch
from stable_baselines3 import DQN

import pathsearch


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=100_000, help="environment steps of training")
    p.add_argument("--seed", type=int, default=0, help="training seed (worlds, starts, network)")
    p.add_argument("--history", default="average:4", help="action history in the observation")
    p.add_argument("--eval-seeds", type=int, default=5, help="evaluation seeds 0..N")
    p.add_argument("--epsilon", type=float, default=0.1, help="exploration while scoring (III-C)")
    args = p.parse_args()
    torch.set_num_threads(1)

    env = gymnasium.make("pathsearch/Static-v0", history=args.history)
    policy = "MlpPolicy" if args.history == "none" else "MultiInputPolicy"
    model = DQN(
        policy,
        env,
        learning_rate=1e-3,
        buffer_size=100_000,
        learning_starts=1_000,
        batch_size=32,
        gamma=0.95,
        train_freq=1,
        gradient_steps=1,
        target_update_interval=250,
        exploration_fraction=0.5,
        exploration_initial_eps=1.0,
        exploration_final_eps=0.1,
        policy_kwargs={"net_arch": [64]},
        seed=args.seed,
        device="cpu",
        verbose=0,
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    train_s = time.perf_counter() - t0
    print(f"trained {args.steps} steps in {train_s:.0f} s ({args.steps / train_s:.0f} steps/s)")

    def act(obs):  # a batch of the still-running starts -> one action each
        return np.asarray(model.predict(obs, deterministic=True)[0])

    t0 = time.perf_counter()
    print(f"| test set | starts | success mean ± std ({args.eval_seeds} seeds) | IQM [95% CI] | steps (successful) |")
    print("|---|---|---|---|---|")
    for name in ("standard", "corner", "above", "below"):
        r = pathsearch.evaluate(
            act, name, epsilon=args.epsilon, seed=range(args.eval_seeds), history=args.history, batched=True
        )
        steps = "-" if r["steps_mean"] is None else f"{r['steps_mean']:.1f}"
        print(
            f"| {name} | {r['starts']} | {r['success_mean']:.2f} ± {r['success_std']:.2f} | "
            f"{r['success_iqm']:.2f} [{r['success_iqm_lo']:.2f}, {r['success_iqm_hi']:.2f}] | {steps} |"
        )
    print(f"scored in {time.perf_counter() - t0:.0f} s")
    follow = pathsearch.evaluate("follow", "standard", epsilon=0.0, seed=range(args.eval_seeds))
    print(f"for comparison, the reference policy follow on standard: {follow['success_mean']:.2f}")


if __name__ == "__main__":
    main()
