"""Fixtures: the shared scans (../shared/data beside the repository, or $CROWNSHAPE_DATA), the
command line (`$CROWNSHAPE_BIN`, else target/release/crownshape), and a PLY reader for its
meshes. Without the data or the binary a test skips with a notice, or fails where
CROWNSHAPE_REQUIRE_DATA=1 (CI)."""

import math
import os
import subprocess
from pathlib import Path

import pytest

from plyfile_lite import read_ply  # noqa: F401  (the tests import it from here)

REPO = Path(__file__).resolve().parents[2]
REQUIRED = os.environ.get("CROWNSHAPE_REQUIRE_DATA") == "1"


def _missing(what: str):
    if REQUIRED:
        pytest.fail(f"{what} is missing and CROWNSHAPE_REQUIRE_DATA=1")
    pytest.skip(f"{what} is missing (set CROWNSHAPE_REQUIRE_DATA=1 to fail instead)")


@pytest.fixture(scope="session")
def data_dir() -> Path:
    d = Path(os.environ.get("CROWNSHAPE_DATA", REPO.parent / "shared" / "data"))
    if not d.is_dir():
        _missing(f"the shared scans folder {d}")
    return d


@pytest.fixture(scope="session")
def scan(data_dir):
    def get(name: str) -> Path:
        p = data_dir / name
        if not p.is_file():
            _missing(f"the scan {p}")
        return p

    return get


@pytest.fixture(scope="session")
def cli() -> Path:
    b = Path(os.environ.get("CROWNSHAPE_BIN", REPO / "target" / "release" / "crownshape"))
    if not b.is_file():
        _missing(f"the command line {b} (cargo build --release)")
    return b


@pytest.fixture
def run_cli(cli):
    def run(*args: str, codes=(0,)) -> subprocess.CompletedProcess:
        out = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True)
        assert out.returncode in codes, out.stderr
        return out

    return run


def assert_same_table(mine, cli):
    """The same rows and columns with the same values, but for the seconds each tree took."""
    assert list(mine.columns) == list(cli.columns)
    assert len(mine) == len(cli)
    for name in mine.columns:
        if name == "seconds":
            continue
        for a, b in zip(mine[name], cli[name]):
            if a is None or (isinstance(a, float) and math.isnan(a)):
                assert b == "" or b is None or (isinstance(b, float) and math.isnan(b)), (name, a, b)
            elif isinstance(b, str) and not isinstance(a, str):
                assert float(b) == a, (name, a, b)
            else:
                assert a == b or str(a) == str(b), (name, a, b)
