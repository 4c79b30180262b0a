"""mypy, as a user's type checker runs on code that imports axxb (it ships py.typed), finds
no error in the package nor in its documented usage (typing_usage.py: README.md,
python/README.md and docs/detect.md written out), and does find the errors of a misuse,
so that a check that passes cannot be one that checked nothing.

mypy is pinned in .venv (python/python.mk); the settings are mypy.ini beside this file,
which `make typecheck` uses too. One cache serves the module's runs, in a temporary folder.
"""
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

import synthetic
import typing_usage

HERE = Path(__file__).resolve().parent
CONFIG = HERE / "mypy.ini"
USAGE = HERE / "typing_usage.py"

needs_mypy = pytest.mark.skipif(importlib.util.find_spec("mypy") is None,
                                reason="mypy is not installed here (make venv pins it)")


@pytest.fixture(scope="module")
def mypy(tmp_path_factory):
    """run(*args) -> (exit code, stdout + stderr) of mypy with mypy.ini, from a folder
    of its own (no other configuration found there), one cache for the module."""
    cache = tmp_path_factory.mktemp("mypy-cache")
    work = tmp_path_factory.mktemp("mypy-work")

    def run(*args):
        r = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(CONFIG),
                            "--cache-dir", str(cache), *map(str, args)],
                           cwd=work, capture_output=True, text=True, timeout=300)
        return r.returncode, r.stdout + r.stderr

    return run


@needs_mypy
def test_the_package_type_checks(mypy):
    code, out = mypy("-p", "axxb")
    assert code == 0 and "Success: no issues found" in out, out
    # the installed package with its modules, not a stray or empty one
    n = int(re.search(r"in (\d+) source files", out).group(1))
    assert n >= 10, out


@needs_mypy
def test_the_documented_usage_type_checks(mypy):
    code, out = mypy(USAGE)
    assert code == 0 and "Success: no issues found in 1 source file" in out, out


MISUSE = '''\
import numpy as np
import axxb

A = np.stack([np.eye(4)] * 3)
est = axxb.calibrat(A, A)
cal = axxb.Calibrator(mount=5)
print(axxb.calibrate(A, A).stauts)
print(axxb.detect_poses("robot.txt", "camera.json", "target.json").calibrate().stauts)
try:
    pass
except axxb.DetectEror:
    pass
'''

#: (line of MISUSE, what mypy says there)
MISUSE_ERRORS = [
    (5, r'Module has no attribute "calibrat".*\[attr-defined\]'),
    (6, r'Argument "mount" to "Calibrator" has incompatible type "int"; expected "str"'
        r'.*\[arg-type\]'),
    (7, r'"Estimate" has no attribute "stauts".*\[attr-defined\]'),
    (8, r'"Estimate" has no attribute "stauts".*\[attr-defined\]'),
    (11, r'Module has no attribute "DetectEror".*\[attr-defined\]'),
]


@needs_mypy
def test_a_misuse_is_reported(mypy, tmp_path):
    path = tmp_path / "misuse.py"
    path.write_text(MISUSE, encoding="utf-8")
    code, out = mypy(path)
    assert code == 1, out
    errors = [line for line in out.splitlines() if ": error: " in line]
    for line, pattern in MISUSE_ERRORS:
        assert any(e.startswith(f"{path}:{line}: error: ") and re.search(pattern, e)
                   for e in errors), (line, pattern, out)
    assert len(errors) == len(MISUSE_ERRORS), out


def test_the_documented_usage_runs(rng):
    """typing_usage.py is code that works, not only code that type-checks: its functions
    that need no files run without an error on synthetic poses."""
    _X, A, B = synthetic.make_data(rng, 30)
    typing_usage.batch(A, B)
    typing_usage.from_opencv(A, B)
    typing_usage.online(A, B)
    typing_usage.conversions()
