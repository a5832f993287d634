"""Registration of the environments with Gymnasium (done on import)."""

from __future__ import annotations

from typing import Any, Dict

import gymnasium

#: The registered ids and the keyword arguments each one sets.
IDS: Dict[str, Dict[str, Any]] = {
    "pathsearch/Static-v0": {"kind": "static"},
    "pathsearch/OneCorner-v0": {"kind": "one-corner"},
    "pathsearch/Rotated-v0": {"kind": "rotated"},
    "pathsearch/RotatedAnyAngle-v0": {"kind": "rotated", "any_angle": True},
    "pathsearch/MultiCorner-v0": {"kind": "multi-corner"},
}


def register_envs() -> None:
    """Registers every id of :data:`IDS` (once): ``gymnasium.make(id)`` builds a
    :class:`pathsearch.PathSearchEnv`, ``gymnasium.make_vec(id, num_envs=N)`` a
    :class:`pathsearch.VectorEnv`. The step limit is the environment's own
    ``max_steps`` (truncation), so no ``TimeLimit`` wrapper is added."""
    for env_id, kwargs in IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="pathsearch.env:PathSearchEnv",
            vector_entry_point="pathsearch.vector:VectorEnv",
            kwargs=dict(kwargs),
        )
