"""``VectorEnv``: N pathsearch environments stepped in one Rust call.

A ``gymnasium.vector.VectorEnv`` with next-step autoreset (Gymnasium 1.x's
default): the step after an episode ends resets that environment instead, its
action ignored, with reward 0 and neither flag set. Observations, rewards,
flags and infos are numpy arrays; no Python code runs per environment.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import gymnasium
import numpy as np
from gymnasium.vector.utils import batch_space

from . import _core
from ._options import check_seed, env_options, spaces
from .env import check_render_scale

try:  # Gymnasium >= 1.1
    from gymnasium.vector import AutoresetMode

    _NEXT_STEP: Any = AutoresetMode.NEXT_STEP
except ImportError:  # pragma: no cover - Gymnasium 1.0
    _NEXT_STEP = "NextStep"


class VectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` copies of :class:`pathsearch.PathSearchEnv` with the same
    keyword arguments (see there). ``reset(seed=s)`` seeds environment ``i``
    with ``s + i`` (or with ``seed[i]`` for a list), so environment ``i``
    follows exactly the single environment reset with that seed.

    ``infos`` holds, per environment, ``world_seed`` (uint64; its mask
    ``_world_seed`` is False for a file world), ``position`` (int64 ``(n, 2)``,
    x then y), ``distance`` (int64, -1 off the map) and ``outcome`` (int8 codes
    into :data:`pathsearch.OUTCOMES`), each with its ``_key`` mask.
    """

    metadata: Dict[str, Any] = {
        "render_modes": ["rgb_array", "ansi"],
        "render_fps": 10,
        "autoreset_mode": _NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        kind: str = "static",
        *,
        render_mode: Optional[str] = None,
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
        render_scale: int = 4,
        **rules: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']}"
            )
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise ValueError(f"num_envs must be an integer, got {num_envs!r}")
        self.render_mode = render_mode
        self.render_scale = check_render_scale(render_scale)
        self.options = env_options(
            kind,
            num_levels=num_levels,
            start_level=start_level,
            world_seed=world_seed,
            world_file=world_file,
            corners=corners,
            any_angle=any_angle,
            target=target,
            generator=generator,
            size=size,
            history=history,
            visit_trace=visit_trace,
            seen_map=seen_map,
            max_steps=max_steps,
            expansion_episodes=expansion_episodes,
            rules=rules,
        )
        self._core = _core.VecEnv(self.options, int(num_envs))
        self.num_envs = int(num_envs)
        self.single_observation_space = spaces(self._core.layout())
        self.single_action_space = gymnasium.spaces.Discrete(4)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    def reset(
        self,
        *,
        seed: Optional[Union[int, Sequence[int]]] = None,
        options: Optional[Dict[str, Any]] = None,
    ) -> Tuple[Any, Dict[str, Any]]:
        """Begins an episode in every environment. ``seed``: an int (environment
        ``i`` gets ``seed + i``) or one seed per environment."""
        if options:
            raise ValueError(f"VectorEnv.reset takes no options, got {sorted(options)}")
        seeds: Optional[list] = None
        if seed is not None:
            if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
                first = check_seed(seed)
                seeds = [check_seed(first + i) for i in range(self.num_envs)]
                super().reset(seed=first)
            else:
                seeds = [check_seed(s) for s in seed]
                if len(seeds) != self.num_envs:
                    raise ValueError(f"{len(seeds)} seeds given for {self.num_envs} environments")
                super().reset(seed=seeds[0])
        elif not self._core.seeded():
            first = int(self.np_random.integers(0, 2**63))
            seeds = [first + i for i in range(self.num_envs)]
        return self._core.reset(seeds)

    def step(self, actions: Any) -> Tuple[Any, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        """One move per environment (int array of shape ``(num_envs,)``, values
        0 up, 1 down, 2 left, 3 right)."""
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":
            raise ValueError(f"actions must be integers in 0..3, got an array of {a.dtype}")
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs},), got {a.shape}")
        if a.dtype != np.int64 or not a.flags.c_contiguous:
            if a.dtype.kind == "u" and a.size and a.max() > 2**63 - 1:
                raise ValueError(f"action {int(a.max())} is outside the action space 0..3")
            a = np.ascontiguousarray(a, dtype=np.int64)
        return self._core.step(a)

    def render(self) -> Union[np.ndarray, str, None]:
        """Environment 0 as an RGB array or as text (by ``render_mode``)."""
        if self.render_mode == "rgb_array":
            return self._core.render_rgb(0, self.render_scale)
        if self.render_mode == "ansi":
            return self._core.render_ansi(0)
        return None

    def world(self, i: int = 0) -> Optional[np.ndarray]:
        """The gray levels of environment ``i``'s current world."""
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < self.num_envs:
            raise ValueError(f"environment {i!r} does not exist ({self.num_envs} environments)")
        return self._core.world(int(i))
