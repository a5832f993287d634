"""Bad input gets ValueError or OSError with the Rust message, never a Rust
panic (pyo3's PanicException, a BaseException)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable, Type

import gymnasium
import numpy as np
import pytest

import pathsearch


def raises(exc: Type[BaseException], match: str, f: Callable[[], Any]) -> BaseException:
    """Runs ``f``, which must raise ``exc`` (and nothing that is not an
    Exception, such as a PanicException) with ``match`` in its message."""
    try:
        f()
    except BaseException as e:  # noqa: BLE001 - a panic must be seen here too
        assert type(e).__name__ != "PanicException", f"a Rust panic crossed into Python: {e}"
        assert isinstance(e, Exception), f"{type(e)}: {e}"
        assert isinstance(e, exc), f"{type(e).__name__}: {e}"
        assert match in str(e), str(e)
        return e
    raise AssertionError(f"no {exc.__name__} raised")


BAD_KWARGS = [
    ({"kind": "square"}, "unknown kind"),
    ({"kind": "static", "corners": (2, 4)}, "--corners"),
    ({"kind": "multi-corner", "corners": (5, 2)}, "MIN is larger than MAX"),
    ({"kind": "multi-corner", "corners": (30, 40)}, "corners fit"),
    ({"kind": "multi-corner", "corners": "2..6"}, "options"),
    ({"kind": "one-corner", "any_angle": True}, "--any-angle"),
    ({"kind": "rotated", "size": (80, 80)}, "leave out --size"),
    ({"kind": "multi-corner", "target": "circle"}, "plus or line"),
    ({"kind": "multi-corner", "generator": "theirs"}, "ours or code"),
    ({"kind": "static", "view": 4}, "view size 4 must be odd"),
    ({"kind": "static", "view": 1001}, "larger than this package accepts"),
    ({"kind": "static", "max_steps": 0}, "max_steps must be at least 1"),
    ({"kind": "static", "max_steps": -3}, "invalid value"),
    ({"kind": "static", "target_reward": float("nan")}, "must be a finite number"),
    ({"kind": "static", "out_of_bounds": "box"}, "map-edge"),
    ({"kind": "static", "start_rule": "random"}, "expansive"),
    ({"kind": "static", "observation": "bytes"}, "halves"),
    ({"kind": "static", "shaping": {"on_path": 0.1, "bonus": 1}}, "unknown field `bonus`"),
    ({"kind": "static", "gravity": 9.8}, "unknown field `gravity`"),
    ({"kind": "static", "history": "average:0"}, "history 'average:0'"),
    ({"kind": "static", "history": "last:100000"}, "at most"),
    ({"kind": "static", "history": "lstm"}, "history 'lstm'"),
    ({"kind": "static", "history": 4}, "expected a string"),
    ({"kind": "static", "seen_map": {"size": 8}}, "seen_map.size 8 must be odd, at least env.view (7)"),
    ({"kind": "static", "seen_map": {"size": 5}}, "seen_map.size 5 must be odd, at least env.view (7)"),
    ({"kind": "static", "seen_map": {"size": 7}, "view": 9}, "seen_map.size 7 must be odd, at least env.view (9)"),
    ({"kind": "static", "seen_map": {"size": 129}}, "at most 127"),
    ({"kind": "static", "seen_map": {"pixels": False, "seen": False, "visits": False}}, "seen_map: at least one of pixels, seen and visits must be on"),
    ({"kind": "static", "seen_map": {"size": 15, "grid": 64}}, "seen_map: unknown field `grid`"),
    ({"kind": "static", "seen_map": {"size": -1}}, "seen_map: invalid value"),
    ({"kind": "static", "seen_map": {"seen": "yes"}}, "seen_map: invalid type"),
    ({"kind": "static", "seen_map": 15}, "seen_map: invalid type"),
    ({"kind": "static", "num_levels": 5}, "kind static has one world"),
    ({"kind": "one-corner", "start_level": 5}, "start_level applies with num_levels"),
    ({"kind": "one-corner", "num_levels": -1}, "invalid value"),
    ({"kind": "one-corner", "world_seed": 3, "num_levels": 4}, "do not apply"),
    ({"kind": "one-corner", "world_seed": 2**64}, "out of the range"),
    ({"kind": "one-corner", "world_seed": 3, "world_file": "x.png"}, "not both"),
    ({"kind": "one-corner", "expansion_episodes": 1.5}, "invalid type"),
    ({"kind": "static", "render_mode": "human"}, "render_mode"),
    ({"kind": "static", "render_scale": 0}, "render_scale"),
]


@pytest.mark.parametrize("kwargs,match", BAD_KWARGS, ids=lambda x: json.dumps(x, default=str) if isinstance(x, dict) else "")
def test_bad_kwargs_raise_value_error_with_the_rust_message(kwargs: dict, match: str) -> None:
    kw = dict(kwargs)
    kind = kw.pop("kind")
    raises(ValueError, match, lambda: pathsearch.PathSearchEnv(kind, **kw))
    raises(ValueError, match, lambda: pathsearch.VectorEnv(2, kind, **kw))


def test_bad_kwargs_through_gymnasium_make() -> None:
    raises(ValueError, "unknown field `colour`", lambda: gymnasium.make("pathsearch/Static-v0", colour=1))
    raises(ValueError, "view size 2", lambda: gymnasium.make_vec("pathsearch/Static-v0", num_envs=2, view=2))


def test_a_code_box_start_rule_on_a_world_without_starts_in_the_box(tmp_path: Path) -> None:
    # a one-corner world drawn near a corner of the map has no start in the code's box
    levels = np.zeros((70, 70), np.uint8)
    levels[3, 3:12] = 150
    levels[3, 12] = 255
    f = tmp_path / "corner.png"
    f.write_bytes(_png(levels))
    raises(ValueError, "no valid start lies in the code's start box", lambda: pathsearch.PathSearchEnv(
        "static", world_file=f, start_rule="code-box"))


def _png(levels: np.ndarray) -> bytes:
    import struct
    import zlib

    h, w = levels.shape
    raw = b"".join(b"\x00" + levels[y].tobytes() for y in range(h))

    def chunk(t: bytes, d: bytes) -> bytes:
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def test_bad_world_files(tmp_path: Path) -> None:
    missing = tmp_path / "missing.png"
    e = raises(FileNotFoundError, "missing.png", lambda: pathsearch.load_world(missing))
    assert isinstance(e, OSError)
    raises(FileNotFoundError, "missing.png", lambda: pathsearch.PathSearchEnv("static", world_file=missing))
    raises(IsADirectoryError if False else OSError, str(tmp_path), lambda: pathsearch.load_world(tmp_path))
    text = tmp_path / "text.png"
    text.write_text("not a png")
    raises(ValueError, "not a readable PNG", lambda: pathsearch.load_world(text))
    good = pathsearch.world_png("static", 0)
    cut = tmp_path / "cut.png"
    cut.write_bytes(good[: len(good) // 2])
    raises(ValueError, "not a readable PNG", lambda: pathsearch.load_world(cut))
    two = pathsearch.generate_world("static", 0).copy()
    two[40, 40] = 100  # a second path level
    f = tmp_path / "two.png"
    f.write_bytes(_png(two))
    raises(ValueError, "stray gray level 100 at pixel (40, 40)", lambda: pathsearch.load_world(f))
    nothing = tmp_path / "blank.png"
    nothing.write_bytes(_png(np.zeros((70, 70), np.uint8)))
    raises(ValueError, "no target", lambda: pathsearch.PathSearchEnv("static", world_file=nothing))
    tiny = tmp_path / "tiny.png"
    tiny.write_bytes(_png(np.zeros((4, 4), np.uint8)))
    raises(ValueError, "out of range", lambda: pathsearch.load_world(tiny))


def test_bad_test_sets(tmp_path: Path, datasets: Path) -> None:
    raises(FileNotFoundError, "nope.json", lambda: pathsearch.load_testset(tmp_path / "nope.json"))
    bad = tmp_path / "bad.json"
    bad.write_text("{\"name\": 3}")
    raises(ValueError, "not a test set", lambda: pathsearch.load_testset(bad))
    bad.write_bytes(b"\xff\xfe")
    raises(ValueError, "not a test set", lambda: pathsearch.load_testset(bad))
    good = json.loads((datasets / "sets" / "standard.json").read_text())
    wrong = dict(good, worlds=[dict(good["worlds"][0], sha256="0" * 64)])
    bad.write_text(json.dumps(wrong))
    raises(ValueError, "does not match its sha256", lambda: pathsearch.load_testset(bad))
    far = dict(good, starts=[dict(good["starts"][0], world=3)])
    bad.write_text(json.dumps(far))
    raises(ValueError, "names world 3", lambda: pathsearch.load_testset(bad))
    off = dict(good, starts=[dict(good["starts"][0], x=500)])
    bad.write_text(json.dumps(off))
    raises(ValueError, "is outside its 70x70 world", lambda: pathsearch.load_testset(bad))
    gone = dict(good, worlds=[{"source": {"file": "gone.png"}, "sha256": good["worlds"][0]["sha256"]}])
    bad.write_text(json.dumps(gone))
    raises(FileNotFoundError, "gone.png", lambda: pathsearch.load_testset(bad))


def test_bad_actions() -> None:
    env = pathsearch.PathSearchEnv("static")
    raises(ValueError, "call reset() before step()", lambda: env.step(0))
    env.reset(seed=0)
    for a in (4, -1, 2**70):
        raises(ValueError, "action", lambda: env.step(a))
    for a in (1.5, "up", None, True, np.array([1, 2])):
        raises(ValueError, "action must be an integer", lambda: env.step(a))
    assert env.step(np.int64(1))[4]["outcome"] == "running"
    env.reset(seed=0, options={"start": (0, 10)})
    env.step(2)  # off the map
    raises(ValueError, "the episode is over", lambda: env.step(2))
    raises(ValueError, "outside the map", lambda: env.reset(options={"start": (70, 3)}))
    raises(ValueError, "start must be a position", lambda: env.reset(options={"start": 5}))
    raises(ValueError, "outside the map", lambda: env.reset(options={"start": (2**40, 3)}))
    raises(ValueError, "outside the map", lambda: env.reset(options={"start": (-1, 3)}))
    raises(ValueError, "unknown reset options", lambda: env.reset(options={"world": 5}))
    for seed in (-1, 2**64, 1.5, "a"):
        raises(ValueError, "seed", lambda: env.reset(seed=seed))


def test_bad_vector_actions_and_seeds() -> None:
    envs = pathsearch.VectorEnv(3, "static")
    envs.reset(seed=0)
    raises(ValueError, "outside the action space", lambda: envs.step(np.array([0, 4, 1])))
    raises(ValueError, "outside the action space", lambda: envs.step(np.array([0, 2**64 - 1, 1], np.uint64)))
    raises(ValueError, "integers", lambda: envs.step(np.array([0.0, 1.0, 2.0])))
    raises(ValueError, "shape (3,)", lambda: envs.step(np.array([0, 1])))
    raises(ValueError, "shape (3,)", lambda: envs.step(np.zeros((3, 1), np.int64)))
    raises(ValueError, "2 seeds given for 3", lambda: envs.reset(seed=[1, 2]))
    raises(ValueError, "seed", lambda: envs.reset(seed=[1, -2, 3]))
    raises(ValueError, "num_envs 0", lambda: pathsearch.VectorEnv(0, "static"))
    raises(ValueError, "num_envs 100000", lambda: pathsearch.VectorEnv(100_000, "static"))
    raises(ValueError, "at most 4096", lambda: pathsearch.VectorEnv(5000, "static", visit_trace=True))
    raises(ValueError, "with seen_map each environment", lambda: pathsearch.VectorEnv(5000, "static", seen_map={}))
    raises(ValueError, "environment 3 does not exist", lambda: envs.world(3))
    raises(ValueError, "environment -1 does not exist", lambda: envs.world(-1))
    envs.step(np.array([0, 1, 2], np.int8))  # any integer dtype is fine


def test_bad_evaluate_arguments(tmp_path: Path) -> None:
    raises(ValueError, "epsilon=0", lambda: pathsearch.evaluate("follow", "standard"))
    raises(ValueError, "unknown reference policy 'greedy'", lambda: pathsearch.evaluate("greedy", "standard", epsilon=0))
    raises(ValueError, "seen_map do not apply", lambda: pathsearch.evaluate("follow", "standard", epsilon=0, seen_map={}))
    raises(ValueError, "seen_map.size 4", lambda: pathsearch.evaluate(lambda o: 0, "standard", seen_map={"size": 4}))
    raises(ValueError, "seen_map: unknown field `side`", lambda: pathsearch.evaluate(lambda o: 0, "standard", seen_map={"side": 9}))
    raises(ValueError, "epsilon 1.5", lambda: pathsearch.evaluate(lambda o: 0, "standard", epsilon=1.5))
    raises(ValueError, "policy must be a callable", lambda: pathsearch.evaluate(5, "standard"))
    raises(ValueError, "for view 7", lambda: pathsearch.evaluate(lambda o: 0, "standard", view=5))
    raises(ValueError, "unusable action", lambda: pathsearch.evaluate(lambda o: 7, "standard"))
    raises(ValueError, "unusable action", lambda: pathsearch.evaluate(lambda o: "left", "standard"))
    raises(ValueError, "2 policies for 3 seeds", lambda: pathsearch.evaluate([lambda o: 0] * 2, "standard", seed=[1, 2, 3]))
    raises(ValueError, "returned 1 actions", lambda: pathsearch.evaluate(lambda o: [0], "standard", batched=True))
    raises(FileNotFoundError, "no-such-set", lambda: pathsearch.evaluate(lambda o: 0, tmp_path / "no-such-set"))

    def boom(obs: Any) -> int:
        raise KeyError("from the policy")

    raises(KeyError, "from the policy", lambda: pathsearch.evaluate(boom, "standard"))


def test_a_fresh_world_without_a_start_in_the_code_box_is_a_value_error_not_a_panic() -> None:
    # multi-corner's fresh world of reset seed 16, episode 0 (world seed 16 << 32)
    # has no valid start in the code's start box [15, 54]^2
    env = pathsearch.PathSearchEnv("multi-corner", start_rule="code-box")
    raises(ValueError, "world seed 68719476736: no valid start lies in the code's start box", lambda: env.reset(seed=16))
    raises(ValueError, "call reset() before step()", lambda: env.step(0))
    env.reset(seed=17)  # another seed is fine
    envs = pathsearch.VectorEnv(3, "multi-corner", start_rule="code-box")
    raises(ValueError, "no valid start lies in the code's start box", lambda: envs.reset(seed=15))
    # the autoreset of that lane meets the same world again: the same error
    raises(ValueError, "no valid start lies in the code's start box", lambda: envs.step(np.zeros(3, np.int64)))
    obs, _ = envs.reset(seed=20)
    assert envs.step(np.zeros(3, np.int64))[0].shape == obs.shape == (3, 7, 7)
