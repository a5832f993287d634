"""Worlds and test sets as arrays."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import pathsearch


def test_load_world_gives_the_gray_levels(datasets: Path) -> None:
    w = pathsearch.load_world(datasets / "reference" / "fig1-static-world.png")
    assert w.dtype == np.uint8 and w.shape == (70, 70)
    assert set(np.unique(w)) == {0, 150, 255}
    np.testing.assert_array_equal(w, pathsearch.generate_world("static", 0))
    assert (w == 255).sum() == 5  # the target plus
    # Fig. 1: the horizontal leg y = 18, x = 15..39; the vertical leg x = 15, y = 18..53
    assert w[18, 15:40].tolist() == [150] * 25 and w[18, 40] == 0
    assert (w[18:54, 15] > 0).all() and w[54, 15] == 0


@pytest.mark.parametrize("name", list(pathsearch.BUILTIN_TESTSETS))
def test_checked_in_sets_load_as_the_built_in_ones(name: str, datasets: Path) -> None:
    f = datasets / "sets" / f"{name}.json"
    ts = pathsearch.load_testset(f)
    assert ts.name == name and ts.view == 7
    assert ts.to_json() == f.read_text()
    manifest = {s["name"]: s for s in json.loads((datasets / "manifest.json").read_text())["sets"]}
    assert len(ts) == manifest[name]["starts"] and len(ts.worlds) == manifest[name]["worlds"]
    assert ts.starts.dtype == pathsearch.START_DTYPE
    built = pathsearch.load_testset(name)
    assert built.to_json() == ts.to_json()
    for i in sorted({0, len(ts.worlds) - 1}):
        np.testing.assert_array_equal(ts.worlds[i], built.worlds[i])
    st = ts.starts[len(ts) // 2]
    d = ts.distances(int(st["world"]))
    assert d[st["y"], st["x"]] == st["distance"]
    raw = json.loads(f.read_text())["starts"][len(ts) // 2]
    assert (int(st["x"]), int(st["y"]), int(st["distance"])) == (raw["x"], raw["y"], raw["distance"])


def test_a_set_with_png_worlds_beside_it(tmp_path: Path) -> None:
    png = pathsearch.world_png("multi-corner", 3)
    (tmp_path / "w.png").write_bytes(png)
    base = json.loads(pathsearch.load_testset("standard").to_json())
    import hashlib

    base["name"] = "mine"
    base["worlds"] = [{"source": {"file": "w.png"}, "sha256": hashlib.sha256(png).hexdigest()}]
    env = pathsearch.PathSearchEnv("multi-corner", world_seed=3, start_rule="uniform")
    base["starts"] = [
        {"world": 0, "x": p[0], "y": p[1], "distance": 0, "corners": 0}
        for p in {env.reset(seed=s)[1]["position"] for s in range(20)}
    ]
    f = tmp_path / "mine.json"
    f.write_text(json.dumps(base))
    ts = pathsearch.load_testset(f)
    assert ts.world_seeds == [None] and len(ts) == len(base["starts"])
    np.testing.assert_array_equal(ts.worlds[0], pathsearch.generate_world("multi-corner", 3))
    r = pathsearch.evaluate("oracle", ts, epsilon=0.0)
    assert r["success_mean"] == 1.0
