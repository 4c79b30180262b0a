"""The annotations shipped with py.typed admit what the functions take at run time.

Read by introspection (typing.get_type_hints, and the source of axxb/__init__.py), with no
type checker (test_typing_mypy.py runs mypy). Before these, a type checker refused the
documented usage: numpy arrays for calibrate_hand_eye, np.arange for t=, np.float32 for
a float keyword, and every lazily loaded axxb.detect name was an `object`.
"""
import ast
import inspect
import typing
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

import axxb


def _members(hint):
    """The classes a hint's Union is made of (the hint itself when it is no Union)."""
    if typing.get_origin(hint) is typing.Union:
        return [m for arg in typing.get_args(hint) for m in _members(arg)]
    return [hint]


def _admits(hint, value):
    return any(isinstance(m, type) and isinstance(value, m) for m in _members(hint))


@pytest.mark.parametrize("function, names", [
    (axxb.calibrate_hand_eye, ["R_gripper2base", "t_gripper2base", "R_target2cam",
                               "t_target2cam"]),
    (axxb.calibrate, ["t"]),
    (axxb.Calibrator.push_many, ["t"]),
])
def test_array_arguments_are_array_like(function, names):
    hints = typing.get_type_hints(function)
    for name in names:
        hint = hints[name]
        assert hint == npt.ArrayLike or hint == typing.Optional[npt.ArrayLike], (name, hint)


def _number_parameters():
    """(function, parameter, a numpy scalar of its kind) for every number keyword."""
    out = []
    for function in (axxb.Calibrator.__init__, axxb.from_quat, axxb.check_pose,
                     axxb.to_quat, axxb.to_rvec):
        for p in inspect.signature(function).parameters.values():
            kind = type(p.default)
            if kind in (float, int, bool):
                out.append((function, p.name, {float: np.float32(1.5), int: np.int64(5),
                                               bool: np.True_}[kind]))
    return out


@pytest.mark.parametrize("function, name, value", _number_parameters(),
                         ids=lambda x: getattr(x, "__qualname__", None) or str(x))
def test_number_keywords_admit_numpy_scalars(function, name, value):
    hint = typing.get_type_hints(function)[name]
    assert _admits(hint, value), hint
    assert _admits(hint, value.item())  # and Python's own


def test_push_t_admits_a_numpy_scalar():
    hint = typing.get_type_hints(axxb.Calibrator.push)["t"]
    assert _admits(hint, np.float32(1.0)) and _admits(hint, 1.0)


def test_a_type_checker_reads_the_detect_names_as_axxb_detects():
    """The names that __getattr__ loads at first use are imported for type checkers
    only, all of them and from axxb.detect; __getattr__ itself is out of their sight
    (it made every attribute, a misspelt one too, an `object`)."""
    source = Path(axxb.__file__).read_text(encoding="utf-8")
    guarded = [node for node in ast.parse(source).body if isinstance(node, ast.If)
               and ast.unparse(node.test).endswith("TYPE_CHECKING")]
    assert len(guarded) == 1
    imported = [(n.module, a.name, a.asname) for n in guarded[0].body
                if isinstance(n, ast.ImportFrom) for a in n.names]
    assert sorted(name for _m, name, _a in imported) == sorted(axxb._DETECT_NAMES)
    assert {(m, a) for m, _n, a in imported} == {("detect", None)}
    run_time = [n.name for n in guarded[0].orelse if isinstance(n, ast.FunctionDef)]
    assert run_time == ["__getattr__"]
    from axxb import detect
    for name in axxb._DETECT_NAMES:
        assert getattr(axxb, name) is getattr(detect, name)
