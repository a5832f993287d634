"""Worlds and test sets as numpy arrays.

Worlds are ``(height, width)`` uint8 arrays of gray levels: 0 background, one
path level (150 for generated worlds), 255 target. PNG files are read and
checked by the Rust loader (``World::from_png``), test sets as ``bench-suite
--testset`` reads them.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _core

PathLike = Union[str, "os.PathLike[str]"]

#: dtype of :attr:`TestSet.starts`.
START_DTYPE = np.dtype(
    [("world", np.int64), ("x", np.int64), ("y", np.int64), ("distance", np.int64), ("corners", np.int64)]
)


def load_world(path: PathLike) -> np.ndarray:
    """The world in the PNG file ``path`` as gray levels, ``(height, width)``
    uint8. A file that is not a valid world raises ValueError with the reason; a
    file that cannot be read raises OSError."""
    return _core.load_world(os.fspath(path))


def _world_options(
    kind: str,
    corners: Optional[Sequence[int]],
    any_angle: bool,
    target: Optional[str],
    generator: Optional[str],
    size: Optional[Sequence[int]],
) -> Dict[str, Any]:
    from ._options import _pair

    o: Dict[str, Any] = {"kind": kind, "any_angle": any_angle}
    if corners is not None:
        o["corners"] = _pair(corners, "corners")
    if target is not None:
        o["target"] = target
    if generator is not None:
        o["generator"] = generator
    if size is not None:
        o["size"] = _pair(size, "size")
    return o


def generate_world(
    kind: str,
    seed: int,
    *,
    corners: Optional[Sequence[int]] = None,
    any_angle: bool = False,
    target: Optional[str] = None,
    generator: Optional[str] = None,
    size: Optional[Sequence[int]] = None,
) -> np.ndarray:
    """The world ``worldgen --kind KIND --seed SEED`` draws, as gray levels."""
    from ._options import check_seed

    return _core.generate_world(
        check_seed(seed), _world_options(kind, corners, any_angle, target, generator, size)
    )


def world_png(
    kind: str,
    seed: int,
    *,
    corners: Optional[Sequence[int]] = None,
    any_angle: bool = False,
    target: Optional[str] = None,
    generator: Optional[str] = None,
    size: Optional[Sequence[int]] = None,
) -> bytes:
    """The PNG bytes of that world: byte for byte ``worldgen --kind KIND --seed
    SEED``'s output."""
    from ._options import check_seed

    return _core.world_png(
        check_seed(seed), _world_options(kind, corners, any_angle, target, generator, size)
    )


class TestSet:
    """A test set: worlds (``(height, width)`` uint8 arrays) and starts.

    ``starts`` is a structured array with fields ``world`` (index into
    ``worlds``), ``x``, ``y``, ``distance`` (shortest moves to the target) and
    ``corners`` (on the route along the path), in the set's order.
    """

    __test__ = False  # not a pytest test class

    def __init__(self, core: Any) -> None:
        self._core = core
        self.name: str = core.name
        self.description: str = core.description
        self.view: int = core.view
        self.worlds: List[np.ndarray] = [core.world(i) for i in range(core.num_worlds())]
        self.world_seeds: List[Optional[int]] = [core.world_seed(i) for i in range(core.num_worlds())]
        self.world_sha256: List[str] = [core.world_sha256(i) for i in range(core.num_worlds())]
        raw = core.starts()
        starts = np.zeros(len(raw), dtype=START_DTYPE)
        for j, field in enumerate(START_DTYPE.names):
            starts[field] = raw[:, j]
        self.starts: np.ndarray = starts

    def __len__(self) -> int:
        return len(self.starts)

    def __repr__(self) -> str:
        return f"TestSet({self.name!r}, {len(self.worlds)} worlds, {len(self.starts)} starts)"

    def distances(self, i: int) -> np.ndarray:
        """Shortest moves from every cell of world ``i`` to its target, int64."""
        return self._core.distances(i)

    def to_json(self) -> str:
        """The set as ``worldgen testset`` writes it."""
        return self._core.to_json()


#: Names of the built-in test sets (``worldgen testset NAME``).
BUILTIN_TESTSETS = tuple(_core.builtin_testsets())


def load_testset(path: PathLike) -> TestSet:
    """The test set in the JSON file ``path`` (made by ``worldgen testset``, for
    example ``datasets/sets/standard.json``) with its worlds: generated from
    their specs or read from their PNG files (beside the set file), each checked
    against its sha256. A name of :data:`BUILTIN_TESTSETS` that is not a file
    gives that built-in set."""
    p = os.fspath(path)
    if not os.path.exists(p) and p in BUILTIN_TESTSETS:
        return TestSet(_core.builtin_testset(p))
    return TestSet(_core.load_testset(p))
