"""Shared fixtures: the repository, its Rust binaries and the numpy reference.

The Rust binaries (``worldgen``, ``bench-suite``) are taken from
``$PATHSEARCH_BIN_DIR`` when set (``.ci/run`` sets it), else built with
``cargo build --profile test`` in the repository. Without cargo the tests that
need them are skipped, except under CI (``CI=true``), where they fail.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Dict

import pytest

REPO = Path(__file__).resolve().parents[2]
DATASETS = REPO / "datasets"
sys.path.insert(0, str(REPO / "benches" / "peers"))


def _ci() -> bool:
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


@pytest.fixture(scope="session")
def bins() -> Dict[str, Path]:
    """Paths of the ``worldgen`` and ``bench-suite`` binaries."""
    names = ("worldgen", "bench-suite")
    given = os.environ.get("PATHSEARCH_BIN_DIR")
    if given:
        d = Path(given)
    else:
        if shutil.which("cargo") is None or not (REPO / "Cargo.toml").exists():
            if _ci():
                pytest.fail("cargo and the repository are needed for the comparisons with the Rust binaries")
            pytest.skip("no cargo: the comparisons with the Rust binaries need it")
        subprocess.run(
            ["cargo", "build", "--profile", "test", "-q", "-p", "worldgen", "-p", "bench-suite"],
            cwd=REPO,
            check=True,
        )
        target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
        if not target.is_absolute():
            target = REPO / target
        d = target / "debug"
    out = {n: d / n for n in names}
    for n, p in out.items():
        if not p.exists():
            pytest.fail(f"{p} does not exist (build it with cargo build --profile test -p {n})")
    return out


@pytest.fixture(scope="session")
def datasets() -> Path:
    """The repository's ``datasets/`` folder."""
    if not (DATASETS / "manifest.json").exists():
        pytest.fail(f"{DATASETS} is missing")
    return DATASETS
