#!/usr/bin/env python3
"""A plain numpy implementation of pathsearch's task, as a Gymnasium env.

It is the speed baseline of ``benches/peers/python_speed.py`` and, in
``python/tests/test_numpy_reference.py``, a second implementation of the same
rules that pathsearch's environments must agree with step for step. It uses
numpy only (no pathsearch code): a world is a ``(height, width)`` uint8 array of
gray levels (0 background, one path level, 255 target), as
``pathsearch.load_world`` or any PNG reader gives it.

Rules (``worldgen/src/task.rs``):

* Actions 0 up, 1 down, 2 left, 3 right move one pixel (y grows downwards).
* The observation is the ``view x view`` window centred on the agent,
  row-major, outside the map read as background, as 0 / 0.5 / 1
  (``observation="halves"``) or gray level / the image's largest level
  (``"image-max"``), float32.
* Stepping onto a target pixel gives ``target_reward`` and terminates; leaving
  the map (``out_of_bounds="map-edge"``) or the box x, y in [m, size - m],
  m = view // 2 + 1 (``"code-box"``) terminates with the shaping's ``failure``;
  the ``max_steps``-th step that does neither truncates, also with
  ``failure``. Shaping ``on_path`` is added on a path pixel, ``view_sum`` times
  the new view's sum (summed in order, float32) on every step, then ``step`` on
  every step.
* Histories (``agent/src/history.rs``), after each action: ``last:N`` shifts
  the rows and puts the one-hot first; ``sum`` is the share of each action;
  ``normed-sum`` adds the one-hot and divides by the largest value;
  ``average:N`` sets rows N-1..1 to ``(H[j] + H[j-1]) / 2`` (values below
  2^-40 become 0) and row 0 to the one-hot. All float32, zero at the start.
  The visit trace marks the cells of the view the agent has stood on.

Starts: ``reset(options={"start": (x, y)})``, or uniform over the valid starts
(the view shows path and no target) from the env's numpy generator (not the
Rust ChaCha streams, so its starts differ from pathsearch's).
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

import gymnasium
import numpy as np

TINY = np.float32(1.0 / (1 << 40))
DELTAS = ((0, -1), (0, 1), (-1, 0), (1, 0))
RUNNING, TARGET, OUT_OF_BOUNDS, TIME_LIMIT = "running", "target", "out-of-bounds", "time-limit"


def parse_history(history: str) -> Tuple[str, int]:
    """``(kind, n)`` of a history name; ``n`` is the number of rows of 4."""
    if history in ("none",):
        return "none", 0
    if history in ("sum", "normed-sum"):
        return history, 1
    kind, _, n = history.partition(":")
    if kind in ("last", "average") and n.isdigit() and int(n) >= 1:
        return kind, int(n)
    raise ValueError(f"history {history!r}: use none, sum, normed-sum, last:N or average:N")


class NumpyPathEnv(gymnasium.Env):
    """The task on one world, in numpy (see the module docstring)."""

    metadata: Dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        world: np.ndarray,
        *,
        view: int = 7,
        max_steps: int = 500,
        target_reward: float = 1.0,
        out_of_bounds: str = "map-edge",
        observation: str = "halves",
        history: str = "none",
        visit_trace: bool = False,
        shaping: Optional[Dict[str, float]] = None,
    ) -> None:
        levels = np.asarray(world, dtype=np.uint8)
        if levels.ndim != 2 or view % 2 == 0:
            raise ValueError("world must be 2-d and view odd")
        self.levels = levels
        self.height, self.width = levels.shape
        self.view, self.r = view, view // 2
        self.max_steps = max_steps
        self.target_reward = np.float32(target_reward)
        s = shaping or {}
        self.on_path = np.float32(s.get("on_path", 0.0))
        self.view_sum = np.float32(s.get("view_sum", 0.0))
        self.failure = np.float32(s.get("failure", 0.0))
        self.step_reward = np.float32(s.get("step", 0.0))
        target = levels == 255
        path = (levels != 0) & ~target
        self.target, self.path = target, path
        if observation == "halves":
            values = np.where(target, 1.0, np.where(path, 0.5, 0.0))
        elif observation == "image-max":
            top = np.float32(max(int(levels.max()), 1))
            values = levels.astype(np.float32) / top
        else:
            raise ValueError(f"observation {observation!r}: use halves or image-max")
        self.pad = self.r + 1
        self.grid = np.zeros((self.height + 2 * self.pad, self.width + 2 * self.pad), np.float32)
        self.grid[self.pad : self.pad + self.height, self.pad : self.pad + self.width] = values
        if out_of_bounds == "map-edge":
            self.lo, self.hi = (0, 0), (self.width - 1, self.height - 1)
        elif out_of_bounds == "code-box":
            m = view // 2 + 1
            self.lo, self.hi = (m, m), (self.width - m, self.height - m)
        else:
            raise ValueError(f"out_of_bounds {out_of_bounds!r}: use map-edge or code-box")
        self.history_kind, self.rows = parse_history(history)
        self.visit_trace = visit_trace
        self.features = np.zeros((self.rows, 4), np.float32)
        self.counts = np.zeros(4, np.int64)
        image = gymnasium.spaces.Box(0.0, 1.0, (view, view), np.float32)
        if self.rows == 0 and not visit_trace:
            self.observation_space: gymnasium.spaces.Space = image
        else:
            parts: Dict[str, gymnasium.spaces.Space] = {"view": image}
            if self.rows:
                parts["history"] = gymnasium.spaces.Box(0.0, 1.0, (4 * self.rows,), np.float32)
            if visit_trace:
                parts["trace"] = gymnasium.spaces.Box(0.0, 1.0, (view, view), np.float32)
            self.observation_space = gymnasium.spaces.Dict(parts)
        self.action_space = gymnasium.spaces.Discrete(4)
        self.starts = self._valid_starts()
        self.x = self.y = self.steps = 0
        self.visited: set = set()

    def _valid_starts(self) -> np.ndarray:
        v, r = self.view, self.r
        tp = np.zeros((self.height + 2 * r, self.width + 2 * r), np.int64)
        pp = np.zeros_like(tp)
        tp[r : r + self.height, r : r + self.width] = self.target
        pp[r : r + self.height, r : r + self.width] = self.path
        win_t = np.lib.stride_tricks.sliding_window_view(tp, (v, v)).sum(axis=(2, 3))
        win_p = np.lib.stride_tricks.sliding_window_view(pp, (v, v)).sum(axis=(2, 3))
        ys, xs = np.nonzero((win_t == 0) & (win_p > 0))
        return np.stack([xs, ys], axis=1)

    def _obs(self) -> Any:
        y0, x0 = self.y - self.r + self.pad, self.x - self.r + self.pad
        view = self.grid[y0 : y0 + self.view, x0 : x0 + self.view].copy()
        if self.rows == 0 and not self.visit_trace:
            return view
        out: Dict[str, np.ndarray] = {"view": view}
        if self.rows:
            out["history"] = self.features.reshape(-1).copy()
        if self.visit_trace:
            trace = np.zeros((self.view, self.view), np.float32)
            for dy in range(-self.r, self.r + 1):
                for dx in range(-self.r, self.r + 1):
                    if (self.x + dx, self.y + dy) in self.visited:
                        trace[dy + self.r, dx + self.r] = 1.0
            out["trace"] = trace
        return out

    def _push(self, a: int) -> None:
        f, kind = self.features, self.history_kind
        if kind == "last":
            f[1:] = f[:-1].copy()
            f[0] = 0.0
            f[0, a] = 1.0
        elif kind == "sum":
            self.counts[a] += 1
            f[0] = self.counts.astype(np.float32) / np.float32(self.counts.sum())
        elif kind == "normed-sum":
            f[0, a] += np.float32(1.0)
            f[0] /= f[0].max()
        elif kind == "average":
            for j in range(self.rows - 1, 0, -1):
                v = (f[j] + f[j - 1]) / np.float32(2.0)
                v[v < TINY] = 0.0
                f[j] = v
            f[0] = 0.0
            f[0, a] = 1.0

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[Any, Dict[str, Any]]:
        """Begins an episode at ``options["start"]`` or a uniformly drawn valid start."""
        super().reset(seed=seed)
        if options and options.get("start") is not None:
            self.x, self.y = (int(c) for c in options["start"])
        else:
            self.x, self.y = (int(c) for c in self.starts[self.np_random.integers(len(self.starts))])
        self.steps = 0
        self.features[:] = 0.0
        self.counts[:] = 0
        self.visited = {(self.x, self.y)}
        return self._obs(), {"position": (self.x, self.y), "outcome": RUNNING}

    def step(self, action: Any) -> Tuple[Any, float, bool, bool, Dict[str, Any]]:
        """One move, with the rules of the module docstring."""
        a = int(action)
        dx, dy = DELTAS[a]
        self.x += dx
        self.y += dy
        self.steps += 1
        self._push(a)
        if self.visit_trace:
            self.visited.add((self.x, self.y))
        obs = self._obs()
        x, y = self.x, self.y
        on_map = 0 <= x < self.width and 0 <= y < self.height
        inside = self.lo[0] <= x <= self.hi[0] and self.lo[1] <= y <= self.hi[1]
        is_target = on_map and bool(self.target[y, x])
        is_path = on_map and bool(self.path[y, x])
        reward = np.float32(0.0)
        if is_target:
            reward += self.target_reward
            outcome = TARGET
        elif not inside:
            reward += self.failure
            outcome = OUT_OF_BOUNDS
        elif self.steps >= self.max_steps:
            reward += self.failure
            outcome = TIME_LIMIT
        else:
            outcome = RUNNING
        if self.on_path != 0 and is_path:
            reward += self.on_path
        if self.view_sum != 0:
            view = obs if isinstance(obs, np.ndarray) else obs["view"]
            reward += self.view_sum * np.cumsum(view.reshape(-1), dtype=np.float32)[-1]
        if self.step_reward != 0:
            reward += self.step_reward
        terminated = outcome in (TARGET, OUT_OF_BOUNDS)
        truncated = outcome == TIME_LIMIT
        return obs, float(reward), terminated, truncated, {"position": (x, y), "outcome": outcome}
