"""Shared paths and fixtures of the Python tests (run: make test-python)."""
import os
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
#: ../shared/data/real relative to the repository root (DESIGN.md section 7).
REAL_DATA = REPO.parent / "shared" / "data" / "real"
#: The CLI of issue 5, when it has been built.
CLI = REPO / "build" / "axxb"


def real_files():
    if not REAL_DATA.is_dir():
        return []
    return sorted(REAL_DATA.glob("*.txt"))


def mount_of(path) -> str:
    """The mount named by a stream's "# mount: ..." header line."""
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"#\s*mount:\s*(eye-in-hand|eye-to-hand)\b", line)
            if m:
                return m.group(1)
    raise AssertionError(f"{path}: no '# mount:' header line")


@pytest.fixture
def rng(request):
    """A seeded generator; the seed is derived from the test's name and printed."""
    import zlib

    import numpy as np

    # the file's name and the test's, not the node id: that is relative to pytest's
    # rootdir, so a run from tests/python would draw other data than `make test`
    seed = zlib.crc32(f"{request.node.path.name}::{request.node.name}".encode())
    print(f"seed {seed}")
    return np.random.default_rng(seed)


def pytest_report_header(config):
    lines = [f"axxb real data: {REAL_DATA} ({'present' if REAL_DATA.is_dir() else 'MISSING'})",
             f"axxb CLI: {CLI} ({'present' if os.access(CLI, os.X_OK) else 'not built'})"]
    return lines
