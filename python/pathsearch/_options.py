"""The keyword arguments shared by the environments, the vector env and scoring.

Everything here only gathers arguments into the dict that the Rust side reads
(``pathsearch._core``); every check is made there, so a bad value is refused
with the Rust message.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import gymnasium
import numpy as np

#: The kinds of world, as ``worldgen --kind`` names them.
KINDS: Tuple[str, ...] = ("static", "one-corner", "rotated", "multi-corner")

#: Names of the task-rule options besides ``max_steps`` (the fields of
#: ``worldgen::task::EnvConfig``); each defaults to the Rust default.
RULES: Tuple[str, ...] = (
    "view",
    "target_reward",
    "shaping",
    "out_of_bounds",
    "start_rule",
    "observation",
)


def env_options(
    kind: str,
    *,
    num_levels: int = 0,
    start_level: int = 0,
    world_seed: Optional[int] = None,
    world_file: Optional[Union[str, "os.PathLike[str]"]] = None,
    corners: Optional[Sequence[int]] = None,
    any_angle: bool = False,
    target: Optional[str] = None,
    generator: Optional[str] = None,
    size: Optional[Sequence[int]] = None,
    history: str = "none",
    visit_trace: bool = False,
    seen_map: Optional[Dict[str, Any]] = None,
    max_steps: int = 500,
    expansion_episodes: int = 250,
    rules: Optional[Dict[str, Any]] = None,
) -> Dict[str, Any]:
    """The options dict of an environment for ``_core.Env`` and ``_core.VecEnv``."""
    options: Dict[str, Any] = {
        "kind": kind,
        "num_levels": num_levels,
        "start_level": start_level,
        "any_angle": any_angle,
        "history": history,
        "visit_trace": visit_trace,
        "expansion_episodes": expansion_episodes,
    }
    if seen_map is not None:
        options["seen_map"] = seen_map  # read and checked by the Rust config
    if world_seed is not None:
        options["world_seed"] = world_seed
    if world_file is not None:
        options["world_file"] = os.fspath(world_file)
    if corners is not None:
        options["corners"] = _pair(corners, "corners")
    if target is not None:
        options["target"] = target
    if generator is not None:
        options["generator"] = generator
    if size is not None:
        options["size"] = _pair(size, "size")
    options["rules"] = rule_options(max_steps, rules or {})
    return options


def rule_options(max_steps: int, rules: Dict[str, Any]) -> Dict[str, Any]:
    """The task rules as the Rust ``EnvConfig`` reads them (unknown names are
    refused there, with the list of known ones)."""
    out = dict(rules)
    out["max_steps"] = max_steps
    return out


def _pair(value: Any, name: str) -> Any:
    """A (min, max) or (width, height) pair as a list; other shapes are left for
    the Rust side to refuse."""
    if isinstance(value, (str, bytes)):
        return value
    try:
        return list(value)
    except TypeError:
        return value


def spaces(layout: Tuple[int, int, bool, Optional[Tuple[int, int, int]]]) -> gymnasium.spaces.Space:
    """The observation space of one environment: ``Box(0, 1, (view, view))``, or
    a ``Dict`` of ``view``, ``history``, ``trace`` and ``seen_map`` (``(channels,
    size, size)``) when those are on."""
    view, history, trace, seen_map = layout
    image = gymnasium.spaces.Box(0.0, 1.0, (view, view), np.float32)
    if history == 0 and not trace and seen_map is None:
        return image
    parts: Dict[str, gymnasium.spaces.Space] = {"view": image}
    if history > 0:
        parts["history"] = gymnasium.spaces.Box(0.0, 1.0, (history,), np.float32)
    if trace:
        parts["trace"] = gymnasium.spaces.Box(0.0, 1.0, (view, view), np.float32)
    if seen_map is not None:
        parts["seen_map"] = gymnasium.spaces.Box(0.0, 1.0, tuple(seen_map), np.float32)
    return gymnasium.spaces.Dict(parts)


def check_seed(seed: Any) -> int:
    """A seed as a Python int in 0..2^64, else ValueError."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an integer in 0..2^64, got {seed!r}")
    s = int(seed)
    if not 0 <= s < 2**64:
        raise ValueError(f"seed {s} must be in 0..2^64")
    return s
