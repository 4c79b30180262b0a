"""Array checks made before anything reaches C: shape, dtype, finiteness.

Every failure is an InvalidInputError whose message names the argument and, for a batch,
the index of the sample at fault.
"""
from __future__ import annotations

import math
import numbers
from typing import Any, Optional, Tuple, Union

import numpy as np

from ._axxb import lib
from ._errors import InvalidInputError, from_status

__all__ = ["as_real_array", "as_pose", "as_poses", "check_finite", "real_scalar",
           "RealNumber", "IntNumber", "Flag"]

# The annotations of what real_scalar and the integer and flag keywords take: numpy's
# scalars too (np.float32(20), np.int64(5), np.True_), which a bare float, int or bool
# refuses in a type checker.
RealNumber = Union[float, np.floating, np.integer]
IntNumber = Union[int, np.integer]
Flag = Union[bool, np.bool_]


#: A decimal number as strtod reads it, ASCII digits only (the stream's, and every number
#: of axxb-detect's inputs): sign, digits with a point, exponent.
DECIMAL_SYNTAX = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"


def real_scalar(value: Any) -> Optional[float]:
    """value as a float when it is a real number (an int, a float, a numpy real scalar),
    else None: a bool or a string is refused rather than taken as a number, as everywhere
    in the package ("607" is a value written wrong). An int beyond the doubles is an
    infinity of its sign; the range is the caller's to check."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None
    try:
        return float(value)
    except OverflowError:
        # value < 0 rather than 0 < value: numbers.Real declares __lt__, not __gt__
        return -math.inf if value < 0 else math.inf


# Exactly these types (type(True) is bool, not int): no bool is inside them.
_PLAIN_NUMBERS = frozenset([float, int, np.float64])


def _bool_at(a: Any) -> Optional[Tuple[int, ...]]:
    """Where the first bool (or array of bools) is inside the lists and tuples of a, or
    None: numpy converts it silently when floats stand beside it."""
    if isinstance(a, (bool, np.bool_)) or (isinstance(a, np.ndarray) and a.dtype.kind == "b"):
        return ()
    if isinstance(a, (list, tuple)):
        for i, item in enumerate(a):
            if type(item) in _PLAIN_NUMBERS:  # the common leaves, skipped without a
                continue  # call (a 4x4 list of floats was 21 calls, 8 us a pose pushed)
            inner = _bool_at(item)
            if inner is not None:
                return (i, *inner)
    return None


def as_real_array(name: str, a: Any, batch: bool = False) -> np.ndarray:
    """a as a float64 ndarray; InvalidInputError unless it holds real numbers (int or
    float; not bool, complex, str or object, nor a bool in a list of numbers). With
    batch, the first axis is the sample index, set as the error's index."""
    try:
        arr = np.asarray(a)
    except (ValueError, TypeError) as e:  # ragged nested sequences
        raise InvalidInputError(f"{name}: not an array of numbers ({e})", argument=name) from None
    if arr.dtype.kind == "O" and arr.ndim == 0:
        # numpy wraps what it cannot read as a sequence (a generator, None, a dict) in a
        # 0-d object array: name the type the user passed, not "dtype object"
        raise InvalidInputError(f"{name}: expected real numbers in an array or a sequence "
                                f"(list, tuple), got {type(a).__name__}", argument=name)
    if arr.dtype.kind not in "iuf":
        raise InvalidInputError(
            f"{name}: expected real numbers, got an array of dtype {arr.dtype}", argument=name
        )
    where = _bool_at(a) if isinstance(a, (list, tuple)) else None
    if where is not None:
        raise InvalidInputError(f"{name}{_index_str(where)}: expected real numbers, got bool",
                                argument=name, index=where[0] if batch else None)
    # ascontiguousarray makes a 0-d array 1-d: keep the shape, so that a scalar is
    # reported (and refused) as the scalar it is
    return np.ascontiguousarray(arr, dtype=np.float64).reshape(arr.shape)


def _index_str(idx: Tuple[int, ...]) -> str:
    return "".join(f"[{int(i)}]" for i in idx)


def check_finite(name: str, arr: np.ndarray, batch: bool) -> None:
    """InvalidInputError (status nonfinite) at the first NaN or infinity of arr. With
    batch, the first axis is the sample index and the message names it."""
    if np.isfinite(arr).all():
        return
    where = tuple(np.argwhere(~np.isfinite(arr))[0])
    if batch:
        raise from_status(
            lib.AXXB_ERR_NONFINITE,
            argument=name,
            index=int(where[0]),
            detail=f"entry {_index_str(where[1:])} is {arr[where]}",
        )
    raise from_status(
        lib.AXXB_ERR_NONFINITE, argument=name, detail=f"entry {_index_str(where)} is {arr[where]}"
    )


def as_pose(name: str, a: Any) -> np.ndarray:
    """One 4x4 rigid transform as a C-contiguous float64 array (finite; rigidity is checked
    by the C library)."""
    arr = as_real_array(name, a)
    if arr.shape != (4, 4):
        raise InvalidInputError(f"{name}: expected a 4x4 matrix, got shape {arr.shape}",
                                argument=name)
    check_finite(name, arr, batch=False)
    return arr


def as_poses(name: str, a: Any, n: Optional[int] = None) -> np.ndarray:
    """A batch of 4x4 transforms, shape (N, 4, 4), C-contiguous float64, finite. A single
    4x4 is not accepted here (say [T] for a batch of one); an empty list is the batch of
    none."""
    arr = as_real_array(name, a, batch=True)
    if arr.shape == (0,):  # an empty list: the empty batch, as np.empty((0, 4, 4)) is
        arr = arr.reshape(0, 4, 4)
    if arr.ndim != 3 or arr.shape[1:] != (4, 4):
        raise InvalidInputError(f"{name}: expected shape (N, 4, 4), got {arr.shape}",
                                argument=name)
    if n is not None and arr.shape[0] != n:
        raise InvalidInputError(f"{name}: expected {n} poses, got {arr.shape[0]}", argument=name)
    check_finite(name, arr, batch=True)
    return arr
