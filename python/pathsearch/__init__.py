"""pathsearch: seeded path-search worlds as Gymnasium environments.

An agent on a 70 x 70 grayscale map (background 0, one gray path, a white
target) sees a 7 x 7 window and moves one pixel per step; reward 1 at the
target. Everything runs in the Rust crates of the pathsearch workspace
(``pathsearch._core``); importing this package registers the environments::

    import gymnasium, pathsearch
    env = gymnasium.make("pathsearch/MultiCorner-v0", num_levels=100)
    obs, info = env.reset(seed=0)

* :class:`PathSearchEnv`, registered as :data:`IDS`;
* :class:`VectorEnv`: N environments in one Rust call
  (``gymnasium.make_vec(id, num_envs=N)``);
* :func:`load_world`, :func:`load_testset`, :func:`generate_world`,
  :func:`world_png`: worlds and test sets as numpy arrays;
* :func:`evaluate`: a policy's score with the bench-suite's rules and
  statistics.
"""

from . import _core
from ._options import KINDS, RULES
from ._registration import IDS, register_envs
from .data import (
    BUILTIN_TESTSETS,
    START_DTYPE,
    TestSet,
    generate_world,
    load_testset,
    load_world,
    world_png,
)
from .env import PathSearchEnv
from .evaluate import evaluate
from .vector import VectorEnv

#: Outcome names; vector infos give ``outcome`` as an index into this tuple.
OUTCOMES = tuple(_core.outcomes())
#: First held-out (test) world seed, 2^63; training seeds lie below it.
TEST_SEED_BASE: int = _core.TEST_SEED_BASE
__version__: str = _core.__version__

register_envs()

__all__ = [
    "BUILTIN_TESTSETS",
    "IDS",
    "KINDS",
    "OUTCOMES",
    "RULES",
    "START_DTYPE",
    "TEST_SEED_BASE",
    "PathSearchEnv",
    "TestSet",
    "VectorEnv",
    "evaluate",
    "generate_world",
    "load_testset",
    "load_world",
    "register_envs",
    "world_png",
]
