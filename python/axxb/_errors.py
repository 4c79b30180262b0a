"""The exception hierarchy, and the mapping from C status codes to it.

    Error                          root of everything axxb raises on purpose
    +-- InvalidInputError          (also ValueError) bad poses: NaN/Inf, wrong shape or
    |                              dtype, not rigid, not orthonormal, reflection,
    |                              non-unit quaternion, a coordinate beyond 1e30; a
    |                              time stamp that is not a finite number
    +-- ConfigError                (also ValueError) a keyword out of range or of the
    |                              wrong type (an unknown keyword is Python's TypeError)
    +-- StreamError                (also ValueError) a bad line, when asked to raise
    +-- DegenerateError            the data cannot determine the result asked for
    +-- SolverError                the least-squares back end failed

Messages of errors that come from the C library are its axxb_strerror() sentence,
prefixed with the argument (and index) at fault. Every error carries:
  status    the C status token (axxb_status_name: "nonfinite", "degenerate_pair", ...),
            or None for a check made in Python only (a wrong shape);
  code      the C status value (negative int) or None;
  argument  the name of the argument at fault, or None;
  index     the index of the sample at fault, or None.
"""
from __future__ import annotations

import os
import sys
import warnings
from types import FrameType
from typing import Any, Dict, Optional, Type

import numpy as np

from ._axxb import ffi, lib

__all__ = [
    "Error",
    "InvalidInputError",
    "ConfigError",
    "StreamError",
    "DegenerateError",
    "SolverError",
    "StreamWarning",
    "UnitWarning",
    "strerror",
    "status_name",
    "status_code",
]


def strerror(code: int) -> str:
    """axxb_strerror(code): the C library's sentence for a status value."""
    return ffi.string(lib.axxb_strerror(code)).decode("ascii")


def status_name(code: int) -> str:
    """axxb_status_name(code): the lower-case token ("ok", "nonfinite", ...)."""
    return ffi.string(lib.axxb_status_name(code)).decode("ascii")


def _status_codes() -> Dict[str, int]:
    """token -> C value for every status the library names. Read from the library itself
    (the enum's values and axxb_status_name, which says "unknown" for a value that is no
    status) rather than listed here, so that a status added to axxb.h cannot be missing."""
    declared = ffi.typeof("axxb_status").relements.values()
    candidates = set(declared) | set(range(min(declared) - 64, 1))
    table = {status_name(c): c for c in sorted(candidates, reverse=True)}
    table.pop("unknown", None)
    return table


_STATUS_CODES = _status_codes()


def status_code(name: str) -> int:
    """The C status value of a token from status_name() (KeyError if unknown)."""
    return _STATUS_CODES[name]


class Error(Exception):
    """Root of the exceptions axxb raises. See the module docstring for the attributes."""

    def __init__(
        self,
        message: str,
        *,
        code: Optional[int] = None,
        argument: Optional[str] = None,
        index: Optional[int] = None,
    ) -> None:
        super().__init__(message)
        self.code = code
        self.status = status_name(code) if code is not None else None
        self.argument = argument
        self.index = index

    def __reduce__(self) -> Any:  # keep the attributes through pickle
        return (_rebuild, (type(self), str(self), self.__dict__))


def _rebuild(cls: Type[Error], message: str, state: Dict[str, Any]) -> Error:
    e = cls.__new__(cls)
    Exception.__init__(e, message)
    e.__dict__.update(state)
    return e


class InvalidInputError(Error, ValueError):
    """A pose (or a batch of poses) that is not valid input: wrong shape or dtype, NaN or
    infinity, a translation coordinate beyond AXXB_MAX_COORDINATE (1e30), not a rigid
    transform, not orthonormal within tolerance, a reflection, or a quaternion that is not
    of unit norm; or a time stamp that is not a finite real number. Nothing was changed by
    the call that raised it."""


class ConfigError(Error, ValueError):
    """A configuration keyword (or tolerance argument) that is out of range or of the
    wrong type; the message states the valid range. An unknown keyword is Python's own
    TypeError, as for any function."""


class StreamError(Error, ValueError):
    """A bad line in a pose stream, raised when on_bad_line="raise". Attributes file, line
    (1-based) and reason say where and what."""

    def __init__(self, message: str, *, file: str, line: int, reason: str,
                 code: Optional[int] = None) -> None:
        super().__init__(message, code=code)
        self.file = file
        self.line = line
        self.reason = reason


class DegenerateError(Error):
    """The data do not determine the result asked for: too few motions, every motion pair
    degenerate (parallel rotation axes, rotations too small), pure translations, no
    motion, camera translations that do not fix the scale, or data that contradict
    A X = X B (status "inconsistent": the wrong mount, a transform inverted, or camera
    translations in another unit than the robot's)."""


class SolverError(Error):
    """The least-squares back end failed (LAPACK's SVD did not converge)."""


# Characters that make a name read as another on a terminal: C1 controls (0x9b is a CSI
# to some), line and paragraph separators, bidirectional overrides and isolates.
_UNSAFE_NAME_CHARS = frozenset([*range(0x80, 0xA0), 0x2028, 0x2029, *range(0x202A, 0x202F),
                                *range(0x2066, 0x206A)])


def quote_name(name: str) -> str:
    """A file name as the CLI shows it on stderr (stream_quote_name): controls, '\\',
    characters that make it read as another and bytes of no UTF-8 character as \\xHH of
    their bytes; other characters as they are. A newline in a name forged a line."""
    out = []
    for ch in name:
        c = ord(ch)
        if 0xDC80 <= c <= 0xDCFF:  # os.fsdecode's stand-in for an undecodable byte
            out.append(f"\\x{c - 0xDC00:02x}")
        elif (c < 0x20 or c == 0x7F or c == 0x5C or c in _UNSAFE_NAME_CHARS
              or 0xD800 <= c <= 0xDFFF):
            out.append("".join(f"\\x{b:02x}" for b in ch.encode("utf-8", "surrogatepass")))
        else:
            out.append(ch)
    return "".join(out)


def stream_report(file: str, line: int, reason: str) -> str:
    """The CLI's report of a line, "axxb: <file>:<line>: <reason>", file escaped."""
    return f"axxb: {quote_name(file)}:{line}: {reason}"


class StreamWarning(UserWarning):
    """A bad line of a pose stream that was skipped. str() is the CLI's report,
    "axxb: <file>:<line>: <reason>", the file's name escaped as the CLI escapes it
    (quote_name); attributes file, line and reason hold the parts, file as it is."""

    def __init__(self, file: str, line: int, reason: str) -> None:
        super().__init__(stream_report(file, line, reason))
        self.file = file
        self.line = line
        self.reason = reason

    def __reduce__(self) -> Any:
        # pickle calls cls(*self.args), and args holds the message only: rebuild from
        # the parts instead (warnings forwarded by multiprocessing workers are pickled)
        return (type(self), (self.file, self.line, self.reason), self.__dict__)


class ConfigWarning(UserWarning):
    """A keyword that the chosen mode does not read, given a value other than its
    default: it has no effect (gate_sigmas in mode="paper", alpha_deg in mode="fused",
    ...); or a file calibrate_file read no sample of, whose lines have another layout's
    count of numbers (the layout= to pass is named). The CLI says the same on stderr
    (for any flag its mode does not read, at its default too: Python cannot tell a
    default passed from one left out)."""


class ChangeWarning(UserWarning):
    """The change watch (fused mode, camera poses) called a change of the stream: the
    last samples the gate rejected agree with one another and not with the samples
    before it (the camera moved on its mount, or the target or the robot's base did).
    The calibrator calibrates again from them: the samples before segment_start are in
    no later estimate. Attributes: segment_start, the first sample of the new segment,
    and x_changed, whether X no longer fits them. The CLI says the same on stderr, and
    calibrate_file says it as a StreamWarning at the line, as the CLI does."""

    def __init__(self, message: str, segment_start: int, x_changed: bool) -> None:
        super().__init__(message)
        self.segment_start = segment_start
        self.x_changed = x_changed

    def __reduce__(self) -> Any:
        return (type(self), (str(self), self.segment_start, self.x_changed), self.__dict__)


class UnitWarning(UserWarning):
    """A batch gave no estimate from a robot whose positions span far more than
    max_translation (rule 3's d, a length in the poses' unit): most likely poses in
    millimetres with d in metres, which refuses every motion; or status "inconsistent"
    with no X that fits, as camera translations in another unit than the robot's give
    (unknown_scale=True fits the unit). The CLI says the same on stderr."""


_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))


def warn_at_caller(warning: Warning) -> None:
    """warnings.warn(warning), attributed to the user's line that called into axxb: the
    first frame outside this package. A fixed stacklevel would be wrong, since the same
    report is made from different call depths (read_stream's generator, calibrate_file,
    its mount headers)."""
    level = 1
    frame: Optional[FrameType] = sys._getframe(0)  # f_back is None at the bottom
    while frame is not None and \
            os.path.dirname(os.path.abspath(frame.f_code.co_filename)) == _PACKAGE_DIR:
        frame, level = frame.f_back, level + 1
    warnings.warn(warning, stacklevel=level)


#: The orthonormal_tol to suggest for rotations read from text rounded to 6 decimals
#: (R^T R - I then off by up to ~3e-6, over the default 1e-6).
_ROUNDED_TOL = 1e-4


def orthonormal_hint(R: Any, tol: float) -> Optional[str]:
    """The detail of a not_orthonormal error for the 3x3 rotation block R: a hint to
    raise orthonormal_tol when R is off by no more than rounding explains, else None
    (a larger error is not rounding, and a larger tolerance would hide it)."""
    off = float(np.abs(np.asarray(R).T @ np.asarray(R) - np.eye(3)).max())
    if tol >= _ROUNDED_TOL or off > _ROUNDED_TOL:
        return None
    return (f"R^T R - I is off by {off:.2g}, over orthonormal_tol={tol:g}: rotations "
            "rounded to 6 decimals, as printed, need a larger one, e.g. "
            "orthonormal_tol=1e-4")


_INPUT = (
    lib.AXXB_ERR_NONFINITE,
    lib.AXXB_ERR_NOT_RIGID,
    lib.AXXB_ERR_ZERO_ROTATION,
    lib.AXXB_ERR_NOT_ORTHONORMAL,
    lib.AXXB_ERR_REFLECTION,
    lib.AXXB_ERR_NOT_UNIT_QUATERNION,
    lib.AXXB_ERR_TOO_LARGE,
    lib.AXXB_ERR_LONG_ROTATION_VECTOR,
)
_DEGENERATE = (
    lib.AXXB_ERR_DEGENERATE_PAIR,
    lib.AXXB_ERR_NO_TRANSLATION,
    lib.AXXB_ERR_TOO_FEW_MOTIONS,
    lib.AXXB_ERR_PARALLEL_AXES,
    lib.AXXB_ERR_NO_ROTATION,
    lib.AXXB_ERR_NO_MOTION,
    lib.AXXB_ERR_NO_SCALE,
    lib.AXXB_ERR_INCONSISTENT,
    lib.AXXB_ERR_NO_AXIS_TRANSLATION,
)


def error_class(code: int) -> Type[Error]:
    """The exception class for a (negative) C status."""
    if code in _INPUT:
        return InvalidInputError
    if code == lib.AXXB_ERR_BAD_CONFIG:
        return ConfigError
    if code in _DEGENERATE:
        return DegenerateError
    if code == lib.AXXB_ERR_SOLVER:
        return SolverError
    return Error


def from_status(
    code: int,
    *,
    argument: Optional[str] = None,
    index: Optional[int] = None,
    detail: Optional[str] = None,
) -> Error:
    """The exception for a C status: message "<argument>[<index>]: <strerror>[ (detail)]"."""
    where = ""
    if argument is not None:
        where = argument if index is None else f"{argument}[{index}]"
        where += ": "
    msg = where + strerror(code)
    if detail:
        msg += f" ({detail})"
    return error_class(code)(msg, code=code, argument=argument, index=index)
