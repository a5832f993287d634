#!/usr/bin/env python3
"""A PyTorch speed peer of pathsearch's ``best`` agent: CleanRL-style, one file.

What it mirrors (``agent::Config::default()``, Table IV of the report):

* Task (``worldgen/src/task.rs``): the world is read from a PNG written by
  ``worldgen --kind static`` (levels 0 background, one path level (Fig. 1: 150), 255 target). Four
  actions Up, Down, Left, Right move one pixel (y grows downwards). Stepping onto
  a target pixel gives reward 1 and terminates; stepping off the map terminates
  with reward 0; the 500th step that does neither truncates with reward 0. The
  observation is the 7x7 window centred on the agent, row-major from the top
  left, outside the map read as background, with intensities 0, 0.5 and 1.
* Starts (``StartSampler``): a valid start's 7x7 window holds at least one path
  pixel and no target pixel; starts are ranked by their breadth-first distance
  to the target over all map cells, then by row and column; episode ``e`` draws
  uniformly from those at distance ``<= d_min + (d_max - d_min) * (e + 1) // 250``
  (expansive sampling over 250 episodes, every valid start from episode 249 on).
* Action history ``average:4`` (``agent/src/history.rs``): 4 rows of 4 values
  (Up, Down, Left, Right), all zero at an episode's start; after each action rows
  3..1 become ``(H[j] + H[j-1]) / 2`` (values below 2^-40 become 0), row 0 the
  action's one-hot. The network input is the 49 view values, then these 16.
* Network (``agent/src/net.rs``): MLP 65-64-4, ReLU, Glorot uniform weights,
  zero biases, float32.
* Learning (``agent/src/dqn.rs``): after each environment step (the transition
  stored first) and from the 1000th environment step on, one learning step on a
  minibatch of 32: targets ``y = r`` for terminated *and* truncated transitions
  (the report's truncation rule), else ``r + 0.95 * max_a Q_target(s', a)``;
  loss = mean over the batch of ``(Q(s, a) - y)^2`` plus ``1e-4 * sum(w^2)`` over
  the two weight matrices (biases excluded); RMSProp with lr 1e-4, rho 0.9 and
  eps 1e-6 added *after* the square root, ``v = rho v + (1 - rho) g^2;
  w -= lr g / (sqrt(v) + eps)``, v from 0 (exactly ``torch.optim.RMSprop`` with
  ``alpha=rho``, no momentum, not centred); the target network is a copy of the
  online one, refreshed after every 250 learning steps. A step with an empty
  replay learns nothing and is not counted.
* Replay (``agent/src/replay.rs``): proportional 0.5, capacity 100 000 split in
  two rings of 50 000; an episode's transitions are held aside and filed at its
  end, into the rewarding ring if it reached the target, else the other; a
  minibatch takes ``round(0.5 * 32) = 16`` from the rewarding ring and 16 from the
  other, each uniformly with replacement, all 32 from one ring while the other is
  empty.
* Exploration: epsilon fixed within an episode, linear from 1 to 0.1 over the
  first half of the schedule (``--schedule-episodes``, default 1000, so 500
  episodes), 0.1 after; a random action is drawn only when exploring, the
  greedy action (first maximum) needs one forward pass of the online network.

Known differences (it is a speed peer; the rules and the work per step are the
same, the random numbers are not):

* Random streams: numpy's PCG64 instead of our ChaCha8 streams, so runs are not
  bit-identical to ours for the same seed (the five processes still draw from
  separate generators).
* Float arithmetic: PyTorch's kernels (BLAS matmuls, summation order) instead of
  our hand-written f32 loops; gradients equal in exact arithmetic only.
* Flushing of tiny values: ours flushes gradients below 2^-60, mean squares
  below f32::MIN_POSITIVE and weights below 2^-40 to zero; here
  ``torch.set_flush_denormal(True)`` flushes only subnormal floats (it serves
  the same purpose, keeping x86 off its slow subnormal path).
* Replay storage: float32 network inputs (s and s' each 65 floats); ours stores
  views as u8 levels and decodes them per minibatch.
* No divergence check, no checkpoints and no evaluation on test sets during or
  after training (ours evaluates every 100 episodes and at the end, and that
  time is inside our ``wall_s``); ``final_success`` here is the share of the last
  ``min(100, episodes)`` *training* episodes that reached the target.
* ``--episodes N`` below ``--schedule-episodes`` runs the first N episodes of the
  longer schedule (epsilon and expansive sampling as in the full run) and stops.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from PIL import Image
from torch import nn

# Table IV / Config::default()
VIEW = 7
MAX_STEPS = 500
TARGET_REWARD = 1.0
HISTORY_ROWS = 4
N_ACTIONS = 4
OBS_LEN = VIEW * VIEW
HIST_LEN = HISTORY_ROWS * N_ACTIONS
INPUT_LEN = OBS_LEN + HIST_LEN
HIDDEN = 64
GAMMA = 0.95
BATCH = 32
LEARNING_STARTS = 1000
LEARN_EVERY = 1
TARGET_UPDATE = 250
L2 = 1e-4
LR = 1e-4
RHO = 0.9
EPS = 1e-6
CAPACITY = 100_000
PORTION = 0.5
EPS_START, EPS_END, ANNEAL_FRACTION = 1.0, 0.1, 0.5
EXPANSION_EPISODES = 250
TINY = 2.0**-40

BACKGROUND, PATH, TARGET = 0, 1, 2
INTENSITY = np.array([0.0, 0.5, 1.0], dtype=np.float32)
# Up, Down, Left, Right as (dx, dy)
DELTAS = ((0, -1), (0, 1), (-1, 0), (1, 0))


def load_world(path: Path) -> np.ndarray:
    """The world's cells (BACKGROUND, PATH, TARGET) as an (h, w) int8 array."""
    img = Image.open(path)
    rgba = np.asarray(img.convert("RGBA"))
    r, g, b, a = (rgba[..., k] for k in range(4))
    if not (np.array_equal(r, g) and np.array_equal(g, b) and (a == 255).all()):
        raise ValueError(f"{path}: not an opaque gray image")
    cells = np.full(r.shape, -1, dtype=np.int8)
    cells[r == 0] = BACKGROUND
    cells[r == 255] = TARGET
    # one path level in 1..254, as worldgen (Fig. 1: 150); the observation is
    # worldgen's default scale (0, 0.5, 1) whatever the level
    path_levels = np.unique(r[(r != 0) & (r != 255)])
    if len(path_levels) != 1:
        raise ValueError(f"{path}: not one path level in 1..254 ({path_levels.tolist()})")
    cells[r == path_levels[0]] = PATH
    if not (cells == TARGET).any():
        raise ValueError(f"{path}: no target pixel")
    return cells


class Env:
    """The task's rules on one world (``worldgen::task::Env``)."""

    def __init__(self, cells: np.ndarray) -> None:
        self.cells = cells
        self.height, self.width = cells.shape
        # padded intensities: the view of a cell one step off the map stays inside
        self.pad = VIEW // 2 + 1
        p = self.pad
        self.grid = np.zeros((self.height + 2 * p, self.width + 2 * p), dtype=np.float32)
        self.grid[p : p + self.height, p : p + self.width] = INTENSITY[cells]
        self.x = 0
        self.y = 0
        self.steps = 0

    def observation(self) -> np.ndarray:
        """The 7x7 view around the agent, flattened row-major (a copy)."""
        r = VIEW // 2
        x0, y0 = self.x - r + self.pad, self.y - r + self.pad
        return self.grid[y0 : y0 + VIEW, x0 : x0 + VIEW].ravel().copy()

    def reset(self, start: tuple[int, int]) -> np.ndarray:
        self.x, self.y = start
        self.steps = 0
        return self.observation()

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, bool]:
        """Observation, reward, terminated, truncated, reached the target."""
        dx, dy = DELTAS[action]
        self.x += dx
        self.y += dy
        self.steps += 1
        obs = self.observation()
        inside = 0 <= self.x < self.width and 0 <= self.y < self.height
        cell = self.cells[self.y, self.x] if inside else BACKGROUND
        if cell == TARGET:
            return obs, TARGET_REWARD, True, False, True
        if not inside:
            return obs, 0.0, True, False, False
        if self.steps >= MAX_STEPS:
            return obs, 0.0, False, True, False
        return obs, 0.0, False, False, False


class StartSampler:
    """The start rule with expansive sampling (``worldgen::task::StartSampler``)."""

    def __init__(self, cells: np.ndarray, expansion: int) -> None:
        h, w = cells.shape
        dist = np.full((h, w), -1, dtype=np.int64)
        queue: deque[tuple[int, int]] = deque()
        for y, x in zip(*np.nonzero(cells == TARGET)):
            dist[y, x] = 0
            queue.append((int(x), int(y)))
        while queue:
            x, y = queue.popleft()
            for dx, dy in DELTAS:
                qx, qy = x + dx, y + dy
                if 0 <= qx < w and 0 <= qy < h and dist[qy, qx] < 0:
                    dist[qy, qx] = dist[y, x] + 1
                    queue.append((qx, qy))
        r = VIEW // 2
        padded = np.zeros((h + 2 * r, w + 2 * r), dtype=np.int8)
        padded[r : r + h, r : r + w] = cells
        starts: list[tuple[int, int, int]] = []
        for y in range(h):
            for x in range(w):
                window = padded[y : y + VIEW, x : x + VIEW]
                if (window == PATH).any() and not (window == TARGET).any():
                    starts.append((int(dist[y, x]), y, x))
        if not starts:
            raise ValueError("the world has no valid start")
        starts.sort()
        self.dists = np.array([d for d, _, _ in starts], dtype=np.int64)
        self.points = [(x, y) for _, y, x in starts]
        self.expansion = expansion

    def pool_size(self, episode: int) -> int:
        n = len(self.points)
        if self.expansion == 0 or episode + 1 >= self.expansion:
            return n
        d_min, d_max = int(self.dists[0]), int(self.dists[-1])
        limit = d_min + (d_max - d_min) * (episode + 1) // self.expansion
        return int(np.searchsorted(self.dists, limit, side="right"))

    def sample(self, episode: int, rng: np.random.Generator) -> tuple[int, int]:
        return self.points[int(rng.integers(self.pool_size(episode)))]


class AverageHistory:
    """The ``average:4`` action history of II-B (``agent::history``)."""

    def __init__(self) -> None:
        self.h = np.zeros((HISTORY_ROWS, N_ACTIONS), dtype=np.float32)

    def reset(self) -> None:
        self.h.fill(0.0)

    def push(self, action: int) -> None:
        h = self.h
        for j in range(HISTORY_ROWS - 1, 0, -1):
            row = (h[j] + h[j - 1]) / np.float32(2.0)
            row[row < TINY] = 0.0
            h[j] = row
        h[0] = 0.0
        h[0, action] = 1.0

    def features(self) -> np.ndarray:
        return self.h.ravel().copy()


class Ring:
    """At most ``cap`` transitions, overwriting the oldest."""

    def __init__(self, cap: int) -> None:
        self.cap = cap
        self.x = np.zeros((cap, INPUT_LEN), dtype=np.float32)
        self.x_next = np.zeros((cap, INPUT_LEN), dtype=np.float32)
        self.action = np.zeros(cap, dtype=np.int64)
        self.reward = np.zeros(cap, dtype=np.float32)
        self.done = np.zeros(cap, dtype=np.float32)
        self.len = 0
        self.next = 0

    def extend(self, ep: "Episode") -> None:
        n = len(ep.action)
        x, xn = np.stack(ep.x), np.stack(ep.x_next)
        a, r, d = np.array(ep.action), np.array(ep.reward), np.array(ep.done)
        # at most cap of them fit; keep the newest, in order
        if n > self.cap:
            x, xn, a, r, d = x[-self.cap :], xn[-self.cap :], a[-self.cap :], r[-self.cap :], d[-self.cap :]
            n = self.cap
        idx = (self.next + np.arange(n)) % self.cap
        self.x[idx], self.x_next[idx] = x, xn
        self.action[idx], self.reward[idx], self.done[idx] = a, r, d
        self.next = (self.next + n) % self.cap
        self.len = min(self.cap, self.len + n)


@dataclass
class Episode:
    """The current episode's transitions, held aside until it ends."""

    x: list[np.ndarray]
    x_next: list[np.ndarray]
    action: list[int]
    reward: list[float]
    done: list[float]

    @staticmethod
    def empty() -> "Episode":
        return Episode([], [], [], [], [])


class ProportionalReplay:
    """Proportional replay (II-C): a rewarding and an other ring, half the capacity each."""

    def __init__(self, capacity: int, portion: float) -> None:
        self.rewarding = Ring(capacity // 2)
        self.other = Ring(capacity // 2)
        self.portion = portion
        self.pending = Episode.empty()

    def push(self, x: np.ndarray, action: int, reward: float, x_next: np.ndarray, done: bool) -> None:
        p = self.pending
        p.x.append(x)
        p.x_next.append(x_next)
        p.action.append(action)
        p.reward.append(reward)
        p.done.append(1.0 if done else 0.0)

    def end_episode(self, rewarding: bool) -> None:
        if self.pending.action:
            (self.rewarding if rewarding else self.other).extend(self.pending)
        self.pending = Episode.empty()

    def __len__(self) -> int:
        return self.rewarding.len + self.other.len

    def sample(self, batch: int, rng: np.random.Generator) -> tuple[torch.Tensor, ...]:
        nr, no = self.rewarding.len, self.other.len
        if nr == 0:
            k = 0
        elif no == 0:
            k = batch
        else:
            k = min(batch, int(np.floor(self.portion * batch + 0.5)))
        ir = rng.integers(nr, size=k) if k else np.empty(0, dtype=np.int64)
        io = rng.integers(no, size=batch - k) if batch - k else np.empty(0, dtype=np.int64)
        parts = [(self.rewarding, ir), (self.other, io)]
        cat = np.concatenate
        x = cat([r.x[i] for r, i in parts])
        xn = cat([r.x_next[i] for r, i in parts])
        a = cat([r.action[i] for r, i in parts])
        rw = cat([r.reward[i] for r, i in parts])
        d = cat([r.done[i] for r, i in parts])
        return (torch.from_numpy(x), torch.from_numpy(a), torch.from_numpy(rw), torch.from_numpy(xn), torch.from_numpy(d))


class QNetwork(nn.Module):
    """MLP 65-64-4 with ReLU, Glorot uniform weights and zero biases."""

    def __init__(self) -> None:
        super().__init__()
        self.hidden = nn.Linear(INPUT_LEN, HIDDEN)
        self.out = nn.Linear(HIDDEN, N_ACTIONS)
        for layer in (self.hidden, self.out):
            nn.init.xavier_uniform_(layer.weight)
            nn.init.zeros_(layer.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(torch.relu(self.hidden(x)))

    def weight_square_sum(self) -> torch.Tensor:
        return self.hidden.weight.pow(2).sum() + self.out.weight.pow(2).sum()


def epsilon_at(episode: int, episodes: int) -> float:
    """``EpsilonSchedule::at``: linear from 1 to 0.1 over the first half, then 0.1."""
    span = ANNEAL_FRACTION * episodes
    t = 1.0 if span <= 0 else min(1.0, episode / span)
    return float(np.float32(EPS_START + (EPS_END - EPS_START) * t))


def train(world: Path, episodes: int, schedule_episodes: int, seed: int) -> dict[str, object]:
    """Trains one agent and returns the figures of the run."""
    torch.set_num_threads(1)
    torch.set_flush_denormal(True)
    torch.manual_seed(seed)
    # separate generators for the processes that draw (as our streams)
    seeds = np.random.SeedSequence(seed).spawn(4)
    start_rng, eps_rng, action_rng, batch_rng = (np.random.default_rng(s) for s in seeds)

    cells = load_world(world)
    env = Env(cells)
    sampler = StartSampler(cells, EXPANSION_EPISODES)
    online = QNetwork()
    target = QNetwork()
    target.load_state_dict(online.state_dict())
    for p in target.parameters():
        p.requires_grad_(False)
    optimizer = torch.optim.RMSprop(online.parameters(), lr=LR, alpha=RHO, eps=EPS, momentum=0.0, centered=False)
    replay = ProportionalReplay(CAPACITY, PORTION)
    history = AverageHistory()
    x_buf = torch.zeros(1, INPUT_LEN)

    env_steps = 0
    learn_steps = 0
    successes: list[bool] = []
    learn_time = 0.0

    def act(obs: np.ndarray, hist: np.ndarray, epsilon: float) -> int:
        if eps_rng.random() < epsilon:
            return int(action_rng.integers(N_ACTIONS))
        x_buf[0, :OBS_LEN] = torch.from_numpy(obs)
        x_buf[0, OBS_LEN:] = torch.from_numpy(hist)
        with torch.no_grad():
            q = online(x_buf)[0].numpy()
        return int(np.argmax(q))

    def learn() -> None:
        nonlocal learn_steps
        x, a, r, xn, d = replay.sample(BATCH, batch_rng)
        with torch.no_grad():
            y = r + GAMMA * target(xn).max(dim=1).values * (1.0 - d)
        q = online(x).gather(1, a.unsqueeze(1)).squeeze(1)
        loss = torch.mean((q - y) ** 2) + L2 * online.weight_square_sum()
        optimizer.zero_grad(set_to_none=False)
        loss.backward()
        optimizer.step()
        learn_steps += 1
        if learn_steps % TARGET_UPDATE == 0:
            target.load_state_dict(online.state_dict())

    t0 = time.perf_counter()
    for e in range(episodes):
        epsilon = epsilon_at(e, schedule_episodes)
        obs = env.reset(sampler.sample(e, start_rng))
        history.reset()
        hist = history.features()
        action = act(obs, hist, epsilon)
        history.push(action)
        while True:
            next_obs, reward, terminated, truncated, reached = env.step(action)
            next_hist = history.features()
            x = np.concatenate((obs, hist))
            x_next = np.concatenate((next_obs, next_hist))
            replay.push(x, action, reward, x_next, terminated or truncated)
            over = terminated or truncated
            if over:
                replay.end_episode(reached)
            env_steps += 1
            if env_steps >= LEARNING_STARTS and env_steps % LEARN_EVERY == 0 and len(replay) > 0:
                tl = time.perf_counter()
                learn()
                learn_time += time.perf_counter() - tl
            if over:
                successes.append(reached)
                break
            obs, hist = next_obs, next_hist
            action = act(obs, hist, epsilon)
            history.push(action)
    wall = time.perf_counter() - t0

    window = successes[-min(100, len(successes)) :]
    return {
        "tool": "torch-peer",
        "episodes": episodes,
        "schedule_episodes": schedule_episodes,
        "seed": seed,
        "env_steps": env_steps,
        "learn_steps": learn_steps,
        "wall_s": wall,
        "steps_per_s": env_steps / wall if wall > 0 else 0.0,
        "learn_wall_s": learn_time,
        "torch_version": torch.__version__,
        "torch_threads": torch.get_num_threads(),
        "numpy_version": np.__version__,
        "python_version": sys.version.split()[0],
        "final_success": float(np.mean(window)) if window else 0.0,
        "final_success_window": len(window),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=1000, help="training episodes to run (default 1000)")
    ap.add_argument(
        "--schedule-episodes",
        type=int,
        default=None,
        help="length of the run the epsilon schedule is laid out for (default: max(episodes, 1000))",
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--world", type=Path, required=True, help="PNG from `worldgen --kind static -o PATH`")
    ap.add_argument("--json", type=Path, default=None, help="write the figures of the run here")
    args = ap.parse_args()
    if args.episodes < 1:
        ap.error("--episodes must be at least 1")
    schedule = args.schedule_episodes if args.schedule_episodes is not None else max(args.episodes, 1000)
    if schedule < args.episodes:
        ap.error("--schedule-episodes must be at least --episodes")
    result = train(args.world, args.episodes, schedule, args.seed)
    text = json.dumps(result, indent=2)
    if args.json is not None:
        args.json.write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
