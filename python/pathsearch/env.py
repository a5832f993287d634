"""``PathSearchEnv``: one pathsearch environment as a ``gymnasium.Env``.

The task runs in Rust (``worldgen::task::Env`` behind ``pathsearch._core.Env``);
this class only adds Gymnasium's spaces, seeding and rendering around it.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import gymnasium
import numpy as np

from . import _core
from ._options import check_seed, env_options, spaces

Observation = Union[np.ndarray, Dict[str, np.ndarray]]


class PathSearchEnv(gymnasium.Env):
    """An agent on a grayscale map sees a ``view x view`` window (7 x 7) and moves
    one pixel per step; reward 1 at the target.

    Worlds (Procgen's protocol):

    * ``num_levels=0`` (default): a new world every episode. After
      ``reset(seed=s)``, episode ``e`` plays world seed ``(s << 32 | e) & (2^63 -
      1)``, as ``bench-suite --train-worlds fresh`` does.
    * ``num_levels=N, start_level=L``: the N worlds of seeds ``L .. L + N``, one
      drawn per episode; they must end at or below 2^63, where the held-out test
      seeds begin.
    * ``world_seed=S``: the one world of seed ``S`` (any seed, held-out ones
      included); ``world_file=PATH``: the one world of a PNG file.
    * ``kind="static"`` has one world, Fig. 1's.

    World parameters: ``corners=(min, max)`` (multi-corner), ``any_angle``
    (rotated), ``target`` (``"plus"`` or ``"line"``), ``generator`` (``"ours"``
    or ``"code"``, multi-corner), ``size=(width, height)``.

    The agent's memory in the observation: ``history`` (``"none"``,
    ``"last:N"``, ``"sum"``, ``"normed-sum"``, ``"average:N"``),
    ``visit_trace`` and ``seen_map`` (``None`` or a dict of the fields of
    ``agent::SeenMapConfig``: ``size`` (15, odd, at least the view), ``pixels``,
    ``seen``, ``visits`` (each True); an egocentric ``(channels, size, size)``
    map of the cells seen in the episode), computed by ``agent::ActionHistory``
    from the actions taken and the views seen.

    Task rules (``worldgen::task::EnvConfig``, Rust defaults): ``max_steps``
    (500 steps), ``view`` (7 pixels, odd), ``target_reward`` (1.0),
    ``shaping`` (a dict of ``on_path``, ``view_sum``, ``failure``, ``step``,
    each 0),
    ``out_of_bounds`` (``"map-edge"`` or ``"code-box"``), ``start_rule``
    (``"expansive"``, ``"uniform"`` or ``"code-box"``), ``observation``
    (``"halves"``: 0, 0.5, 1, or ``"image-max"``), and ``expansion_episodes``
    (250 episodes, for ``start_rule="expansive"``). Any other keyword is
    refused by the Rust config with the list of the known ones.

    Starts are drawn by the start rule from the ChaCha stream of the reset
    seed, exactly as the Rust runner (``agent::train``) draws them;
    ``reset(options={"start": (x, y)})`` sets a start instead.

    ``info`` holds ``world_seed`` (``None`` for a file world), ``position``
    ``(x, y)``, ``distance`` (shortest moves to the target, -1 off the map) and
    ``outcome`` (``"running"``, ``"target"``, ``"out-of-bounds"``,
    ``"time-limit"``).
    """

    metadata: Dict[str, Any] = {"render_modes": ["rgb_array", "ansi"], "render_fps": 10}

    def __init__(
        self,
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
        self._core = _core.Env(self.options)
        self.observation_space = spaces(self._core.layout())
        self.action_space = gymnasium.spaces.Discrete(4)

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[Observation, Dict[str, Any]]:
        """Begins an episode. ``seed`` restarts the world and start streams (the
        same seed gives the same worlds and starts as the Rust runner);
        ``options={"start": (x, y)}`` replaces the start draw."""
        start = None
        if options:
            unknown = set(options) - {"start"}
            if unknown:
                raise ValueError(f"unknown reset options {sorted(unknown)}; the only one is 'start'")
            start = options.get("start")
            if start is not None:
                start = _position(start)
        if seed is not None:
            seed = check_seed(seed)
        super().reset(seed=seed)
        if seed is None and not self._core.seeded():
            seed = int(self.np_random.integers(0, 2**63))
        return self._core.reset(seed, start)

    def step(self, action: Any) -> Tuple[Observation, float, bool, bool, Dict[str, Any]]:
        """One move: 0 up, 1 down, 2 left, 3 right."""
        return self._core.step(action)

    def render(self) -> Union[np.ndarray, str, None]:
        """An RGB array (``render_mode="rgb_array"``; the view's border green, the
        agent red, ``render_scale`` pixels per cell) or text (``"ansi"``)."""
        if self.render_mode == "rgb_array":
            return self._core.render_rgb(self.render_scale)
        if self.render_mode == "ansi":
            return self._core.render_ansi()
        return None

    @property
    def world(self) -> Optional[np.ndarray]:
        """The gray levels of the current world, ``(height, width)`` uint8."""
        return self._core.world()

    @property
    def position(self) -> Tuple[int, int]:
        """The agent's position ``(x, y)``."""
        return self._core.position()

    @property
    def rules(self) -> Dict[str, Any]:
        """The task rules in force (every ``EnvConfig`` field)."""
        import json

        return json.loads(self._core.rules_json())


def _position(start: Any) -> Tuple[int, int]:
    try:
        x, y = start
        x, y = int(x), int(y)
    except (TypeError, ValueError):
        raise ValueError(f"start must be a position (x, y), got {start!r}") from None
    if not (-(2**31) <= x < 2**31 and -(2**31) <= y < 2**31):
        raise ValueError(f"start ({x}, {y}) is outside the map")
    return x, y


def check_render_scale(scale: Any) -> int:
    """The render scale as an int in 1..64, else ValueError."""
    if isinstance(scale, bool) or not isinstance(scale, (int, np.integer)) or not 1 <= scale <= 64:
        raise ValueError(f"render_scale must be an integer in 1..64, got {scale!r}")
    return int(scale)
