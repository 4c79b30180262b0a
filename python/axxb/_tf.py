"""Rigid-transform conversions, by the C library's own functions (so that a pose converted
here is bit for bit the pose the CLI converts)."""
from __future__ import annotations

import math
from typing import Any, Tuple

import numpy as np

from ._arrays import RealNumber, as_pose, as_real_array, real_scalar
from ._axxb import ffi, lib
from ._errors import ConfigError, InvalidInputError, from_status, orthonormal_hint

__all__ = ["DEFAULT_QUAT_TOL", "from_quat", "to_quat", "from_rvec", "to_rvec", "check_pose"]

#: Default tolerance on | |q| - 1 | (AXXB_DEFAULT_QUATERNION_TOL, the CLI's default too).
DEFAULT_QUAT_TOL: float = float(lib.AXXB_DEFAULT_QUATERNION_TOL)


def _vec(name: str, a: Any, n: int, flat: bool = False) -> np.ndarray:
    """a as n numbers: a row or a column too (OpenCV's 3x1 vectors) unless flat."""
    arr = as_real_array(name, a)
    if arr.size != n or arr.ndim > 2 or (flat and arr.shape != (n,)):
        expected = f"{n} numbers, shape ({n},)" if flat else f"{n} numbers"
        raise InvalidInputError(f"{name}: expected {expected}, got shape {arr.shape}",
                                argument=name)
    return np.ascontiguousarray(arr.reshape(n))


def _out() -> Tuple[np.ndarray, Any]:
    T = np.empty((4, 4))
    return T, ffi.from_buffer("axxb_tf *", T, require_writable=True)


#: The C library's range of axxb_tf_check's orthonormal_tol (axxb.h), as axxb_config's.
MAX_ORTHONORMAL_TOL = 0.1
#: The default orthonormal_tol (AXXB_DEFAULT_ORTHONORMAL_TOL), the Calibrator's too.
DEFAULT_ORTHONORMAL_TOL: float = float(lib.AXXB_DEFAULT_ORTHONORMAL_TOL)


def _tolerance(name: str, value: Any, hi: float) -> float:
    """A tolerance argument as a float in [0, hi]; ConfigError otherwise. Checked here
    because the C functions only assert their range, and the extension is built with
    NDEBUG: an out-of-range tolerance would be used as given."""
    expected = "a number >= 0" if hi == math.inf else f"a number in [0, {hi:g}]"
    tol = real_scalar(value)
    if tol is None:
        raise ConfigError(f"{name}={value!r}: expected {expected}", argument=name)
    if not 0.0 <= tol <= hi:  # NaN too
        raise ConfigError(f"{name}={value!r}: out of range, expected {expected}",
                          argument=name)
    return tol


def check_quat_tol(quat_tol: Any) -> float:
    """quat_tol checked as axxb_tf_from_quat needs it (>= 0)."""
    return _tolerance("quat_tol", quat_tol, math.inf)


def check_orthonormal_tol(orthonormal_tol: Any) -> float:
    """orthonormal_tol checked as axxb_tf_check needs it ([0, 0.1])."""
    return _tolerance("orthonormal_tol", orthonormal_tol, MAX_ORTHONORMAL_TOL)


def from_quat(t: Any, q: Any, quat_tol: RealNumber = DEFAULT_QUAT_TOL) -> np.ndarray:
    """4x4 transform from a translation t (3) and a quaternion q = (qx, qy, qz, qw),
    shape (4,).
    A quaternion within quat_tol of unit norm is normalised; farther off raises
    InvalidInputError (status not_unit_quaternion); NaN/Inf raise (status nonfinite)."""
    tol = check_quat_tol(quat_tol)
    tv, qv = _vec("t", t, 3), _vec("q", q, 4, flat=True)  # a 2x2 q is no quaternion
    T, p = _out()
    s = lib.axxb_tf_from_quat(p, ffi.from_buffer("double[]", tv), ffi.from_buffer("double[]", qv),
                              tol)
    if s != lib.AXXB_OK:
        raise from_status(s, argument=_culprit(s, ("t", tv), ("q", qv)))
    return T


def _culprit(status: int, *parts: Tuple[str, np.ndarray]) -> str:
    """The argument a from_quat / from_rvec failure is about: the first with a NaN or
    an infinity when that is the failure, else the rotation (the last)."""
    if status == lib.AXXB_ERR_NONFINITE:
        for name, v in parts:
            if not np.isfinite(v).all():
                return name
    return parts[-1][0]


def from_rvec(t: Any, rvec: Any) -> np.ndarray:
    """4x4 transform from a translation t (3) and a rotation vector (axis * angle, rad)."""
    tv, rv = _vec("t", t, 3), _vec("rvec", rvec, 3)
    T, p = _out()
    s = lib.axxb_tf_from_rvec(p, ffi.from_buffer("double[]", tv), ffi.from_buffer("double[]", rv))
    if s != lib.AXXB_OK:
        raise from_status(s, argument=_culprit(s, ("t", tv), ("rvec", rv)))
    return T


def check_pose(T: Any, orthonormal_tol: RealNumber = DEFAULT_ORTHONORMAL_TOL,
               name: str = "T") -> np.ndarray:
    """T as a checked 4x4 rigid transform (axxb_tf_check); InvalidInputError if not.
    orthonormal_tol: the largest entry of R^T R - I accepted, in [0, 0.1] (ConfigError
    otherwise, as for Calibrator's keyword)."""
    tol = check_orthonormal_tol(orthonormal_tol)
    a = as_pose(name, T)
    s = lib.axxb_tf_check(ffi.from_buffer("axxb_tf *", a), tol)
    if s != lib.AXXB_OK:
        hint = orthonormal_hint(a[:3, :3], tol) if s == lib.AXXB_ERR_NOT_ORTHONORMAL else None
        raise from_status(s, argument=name, detail=hint)
    return a


def _split_pose(T: Any, c_function: Any, n: int,
                orthonormal_tol: RealNumber) -> Tuple[np.ndarray, np.ndarray]:
    """(t (3,), v (n,)) written by a C function f(t, v, T) on a checked rigid T."""
    a = check_pose(T, orthonormal_tol)
    t, v = np.empty(3), np.empty(n)
    c_function(ffi.from_buffer("double[]", t, require_writable=True),
               ffi.from_buffer("double[]", v, require_writable=True),
               ffi.from_buffer("axxb_tf *", a))
    return t, v


def to_quat(T: Any, orthonormal_tol: RealNumber = DEFAULT_ORTHONORMAL_TOL
            ) -> Tuple[np.ndarray, np.ndarray]:
    """(t (3,), q (4,) = qx qy qz qw with qw >= 0) of a rigid 4x4 transform, checked
    as check_pose checks it (orthonormal_tol as there: a pose printed to 6 decimals
    needs about 1e-4)."""
    return _split_pose(T, lib.axxb_tf_to_quat, 4, orthonormal_tol)


def to_rvec(T: Any, orthonormal_tol: RealNumber = DEFAULT_ORTHONORMAL_TOL
            ) -> Tuple[np.ndarray, np.ndarray]:
    """(t (3,), rvec (3,), |rvec| in [0, pi]) of a rigid 4x4 transform, checked as
    to_quat checks it."""
    return _split_pose(T, lib.axxb_tf_to_rvec, 3, orthonormal_tol)

