"""Pose streams: the text format of DESIGN.md section 5, the CLI's input.

One sample a line; fields separated by spaces, tabs or commas; '#' starts a comment;
blank lines, LF, CRLF and lone CR line ends, a UTF-8 byte-order mark before the
first line and a missing final newline are fine. Layouts:

    quat    t  x y z qx qy qz qw  x y z qx qy qz qw        (15 numbers, the default)
    rvec    t  x y z rx ry rz  x y z rx ry rz              (13 numbers, OpenCV tvec/rvec)
    matrix  t  then 12 + 12 numbers: two 3x4 [R | t], row-major   (25 numbers)

The first pose is T_base_gripper, the second T_camera_target. This reader follows
build/axxb's (tools/stream.c) rule for rule, so that a stream gives the same samples,
the same X bit for bit, and the same bad-line reports through Python and through the CLI:

- numbers are what C's strtod reads in full (decimal, hexadecimal floats, inf, nan),
  correctly rounded as Python's float() rounds; a number beyond the range of a double
  makes the line bad;
- quaternions and rotation vectors become matrices through the C library
  (axxb_tf_from_quat with quat_tol, axxb_tf_from_rvec);
- a line longer than 65536 bytes is read from its first 65536 when what is cut is
  blanks or comment (a comment may be of any length: the sample before it, or a header,
  is read), and bad when a field is cut; a line holding a NUL byte is bad;
- a path's or a file's last line without a line end is read, with a StreamWarning
  that the input may have been cut short (a sample cut mid-number reads as a good one).

A line ends at an LF, a CRLF or a lone CR (as Python's universal newlines and the
CLI's reader end it), and at the end of each item the source yields. A path, a binary
file ("rb") or an iterable of bytes gives the CLI's lines byte for byte. A file opened
in text mode gives the same lines, but its encoding decides their bytes (str lines are
encoded to UTF-8 here); open files in binary mode, or pass the path, for the CLI's
results on files that are not UTF-8.

Bad lines never stop a stream. By default each is skipped with a StreamWarning (a
UserWarning of the warnings module) whose text is the CLI's report,
"axxb: <file>:<line>: <reason>"; on_bad_line="skip" skips silently, "raise" raises
StreamError, and a callable f(file, line, reason) is called instead (to collect them).

A "# mount: eye-in-hand" or "# mount: eye-to-hand" comment line before the first sample
names the stream's mount; calibrate_file reads it (see there), read_stream ignores it.
"""
from __future__ import annotations

import math
import os
import re
import warnings
from typing import Any, Callable, Iterable, Iterator, List, NamedTuple, Optional, Tuple, Union

import numpy as np

from ._arrays import DECIMAL_SYNTAX
from ._axxb import ffi, lib
from ._core import (Calibrator, Estimate, batch_refine_wanted, check_keywords,
                    warn_if_units_look_wrong)
from ._errors import (ConfigError, ConfigWarning, InvalidInputError, StreamError,
                      StreamWarning, stream_report, strerror, warn_at_caller)
from ._tf import DEFAULT_QUAT_TOL, check_quat_tol

__all__ = ["LAYOUTS", "MAX_LINE", "Sample", "read_stream", "calibrate_file"]

#: Layout name -> numbers a line.
LAYOUTS = {"quat": 15, "rvec": 13, "matrix": 25}
#: The longest line accepted, in bytes without its line end (the CLI's STREAM_MAX_LINE).
MAX_LINE = 65536
_MAX_FIELDS = 25

Source = Union[str, bytes, "os.PathLike[str]", Iterable[Union[str, bytes]]]
OnBadLine = Union[str, Callable[[str, int, str], Any]]

_SEP = re.compile(rb"[ \t,]+")
# What strtod reads in full, once a field starts like a number ([0-9+-.iInN]).
_DECIMAL = re.compile(DECIMAL_SYNTAX.encode("ascii") + rb"\Z")
_HEX = re.compile(rb"[+-]?0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)(?:[pP][+-]?\d+)?\Z")
_INF = re.compile(rb"[+-]?(?:inf|infinity)\Z", re.IGNORECASE)
_NAN = re.compile(rb"[+-]?nan(?:\([0-9A-Za-z_]*\))?\Z", re.IGNORECASE)
# A "# mount: VALUE" comment line (stream_comment_value in tools/stream.c); VALUE is the
# word after it, up to the first space or tab.
_HEADER_MOUNT = re.compile(rb"[ \t,]*#[ \t,]*(?i:mount):[ \t,]*([^ \t,]*)")  # commas separate
_MOUNTS = ("eye-in-hand", "eye-to-hand")


class Sample(NamedTuple):
    """One line of a stream: time stamp and the two poses (4x4 float64 ndarrays)."""

    t: float
    T_base_gripper: np.ndarray
    T_camera_target: np.ndarray


class _BadLine(Exception):
    def __init__(self, reason: str, code: Optional[int] = None,
                 found: Optional[int] = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.code = code
        self.found = found  # the numbers of a line of the wrong count


def _quote(tok: bytes, limit: int = 24) -> str:
    """The CLI's stream_quote: printable ASCII as is, other bytes and '\\' as \\xHH."""
    out = "".join(chr(c) if 0x20 <= c < 0x7F and c != 0x5C else f"\\x{c:02x}"
                  for c in tok[:limit])
    return out + ("..." if len(tok) > limit else "")


def _number(tok: bytes, where: int) -> float:
    try:
        if _DECIMAL.match(tok):
            v = float(tok)
            if v in (float("inf"), float("-inf")):
                raise OverflowError
            return v
        if _HEX.match(tok):
            return float.fromhex(tok.decode("ascii"))
    except OverflowError:
        raise _BadLine(f'field {where} is out of the range of a double: "{_quote(tok)}"') from None
    if _INF.match(tok) or _NAN.match(tok):
        return float(tok.split(b"(")[0])
    raise _BadLine(f'field {where} is not a number: "{_quote(tok)}"')


def _numbers(line: bytes, layout: str) -> Optional[List[float]]:
    """The numbers of a line, or None for a line with none (blank or comment)."""
    nul = line.find(b"\0")
    if nul >= 0:
        raise _BadLine(f"NUL byte at byte {nul + 1} (binary data?)")
    want = LAYOUTS[layout]
    values: List[float] = []
    for tok in _SEP.split(line.split(b"#", 1)[0]):
        if not tok:
            continue
        if len(values) == _MAX_FIELDS:
            raise _BadLine(f"expected {want} numbers (--layout {layout}), found more than "
                           f"{_MAX_FIELDS}")
        values.append(_number(tok, len(values) + 1))
    if not values:
        return None
    if len(values) != want:
        raise _BadLine(f"expected {want} numbers (--layout {layout}), found {len(values)}",
                       found=len(values))
    return values


def _pose(v: np.ndarray, layout: str, quat_tol: float, finite_matrix: bool) -> np.ndarray:
    T = np.empty((4, 4))
    pT = ffi.from_buffer("axxb_tf *", T, require_writable=True)
    if layout == "quat":
        s = lib.axxb_tf_from_quat(pT, ffi.from_buffer("double[]", v[0:3]),
                                  ffi.from_buffer("double[]", v[3:7]), quat_tol)
    elif layout == "rvec":
        s = lib.axxb_tf_from_rvec(pT, ffi.from_buffer("double[]", v[0:3]),
                                  ffi.from_buffer("double[]", v[3:6]))
    else:  # as read; the calibrator checks rigidity when it is pushed
        T[:3, :] = v.reshape(3, 4)
        T[3, :] = (0.0, 0.0, 0.0, 1.0)
        # finiteness too, where the calibrator will check the line's poses in its order
        # (calibrate_file): the first fully, then the second, as the CLI reports them
        s = lib.AXXB_ERR_NONFINITE if finite_matrix and not np.isfinite(v).all() \
            else lib.AXXB_OK
    if s == lib.AXXB_ERR_NOT_UNIT_QUATERNION:  # worded as tools/axxb.c push_sample words it
        q = [float(x) for x in v[3:7]]  # Python floats overflow to inf without a word
        norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        if norm == 0.0:  # refused whatever quat_tol: "off by 1" within a tolerance of 1
            raise _BadLine("quaternion is zero (norm 0): no rotation, whatever --quat-tol", s)
        raise _BadLine(f"{strerror(s)} (norm {norm:.9g}, off by {abs(norm - 1.0):.2g}; "
                       f"--quat-tol is {quat_tol:g})", s)
    if s != lib.AXXB_OK:
        raise _BadLine(strerror(s), s)
    return T


def _sample(values: List[float], layout: str, quat_tol: float, finite_matrix: bool) -> Sample:
    v = np.array(values)
    if not np.isfinite(v[0]):
        raise _BadLine("time t is not finite")
    k = (LAYOUTS[layout] - 1) // 2
    poses = []
    for name, part in (("T_base_gripper", v[1:1 + k]), ("T_camera_target", v[1 + k:])):
        try:
            poses.append(_pose(np.ascontiguousarray(part), layout, quat_tol, finite_matrix))
        except _BadLine as e:
            raise _BadLine(f"{name}: {e.reason}", e.code) from None
    return Sample(float(v[0]), poses[0], poses[1])


def _open(source: Source) -> Tuple[Iterable[Any], str, Optional[Any]]:
    """(lines, name for reports, file to close or None). Paths are read as bytes."""
    if isinstance(source, (str, bytes, os.PathLike)):
        name = os.fsdecode(source)
        f = open(name, "rb")
        return f, name, f
    attr = getattr(source, "name", None)
    return source, (attr if isinstance(attr, str) else "<stream>"), None


def _as_bytes(raw: Any) -> bytes:
    if isinstance(raw, str):
        return raw.encode("utf-8", errors="surrogateescape")
    if not isinstance(raw, (bytes, bytearray)):
        raise TypeError(f"a pose stream yields lines of str or bytes, not {type(raw).__name__}")
    return bytes(raw)


_LINE_END = re.compile(rb"\r\n|\r|\n")


def _lines_of(items: Iterable[Any]) -> Iterator[Tuple[bytes, bool]]:
    """The lines of the items, without their ends, and whether each had one: tools/
    stream.c's rule, a line ends at an LF, a CRLF or a lone CR. A binary file's items are
    split at LF only, so a CR inside one ends a line too; an LF that starts an item after
    one that ended with a CR is that CR's CRLF."""
    after_cr = False
    for raw in items:
        line = _as_bytes(raw)
        if after_cr and line.startswith(b"\n"):
            line = line[1:]
            if not line:
                after_cr = False
                continue
        after_cr = line.endswith(b"\r")
        if b"\r" not in line and line.find(b"\n") in (-1, len(line) - 1):
            # the common case: one line, LF-ended or not (a str or bytes item may hold
            # many, as read() returns them)
            ended = line.endswith(b"\n")
            yield (line[:-1] if ended else line), ended
            continue
        parts = _LINE_END.split(line)
        ended = line.endswith((b"\n", b"\r"))
        if ended:
            parts.pop()  # the empty text after the last line end
        for i, part in enumerate(parts):
            yield part, ended or i < len(parts) - 1


def _with_last(pairs: Iterator[Tuple[bytes, bool]]) -> Iterator[Tuple[bytes, bool, bool]]:
    """(line, ended, is the last line) of each pair: one line of lookahead."""
    prev = next(pairs, None)
    if prev is None:
        return
    for pair in pairs:
        yield (*prev, False)
        prev = pair
    yield (*prev, True)


def _blank(line: bytes) -> bool:
    """Only separators and comment (tools/stream.c stream_blank)."""
    rest = line.lstrip(b" \t,")
    return not rest or rest.startswith(b"#")


def _cut_holds(kept: bytes, rest: bytes) -> str:
    """What the bytes past a long line's first MAX_LINE hold (the CLI's stream_cut):
    "blank" (separators, or the rest of a comment begun in kept), "comment" (separators,
    then a comment begun past kept) or "fields"."""
    if b"#" in kept:
        return "blank"
    rest = rest.lstrip(b" \t,")
    return "blank" if not rest else "comment" if rest.startswith(b"#") else "fields"


def _reporter(on_bad_line: OnBadLine) -> Callable[[str, int, str, Optional[int]], None]:
    if callable(on_bad_line):
        def call(file: str, line: int, reason: str, code: Optional[int]) -> None:
            on_bad_line(file, line, reason)
        return call
    if on_bad_line == "warn":
        def warn(file: str, line: int, reason: str, code: Optional[int]) -> None:
            warn_at_caller(StreamWarning(file, line, reason))
        return warn
    if on_bad_line == "skip":
        return lambda file, line, reason, code: None
    if on_bad_line == "raise":
        def fail(file: str, line: int, reason: str, code: Optional[int]) -> None:
            raise StreamError(stream_report(file, line, reason), file=file, line=line,
                              reason=reason, code=code)
        return fail
    raise ConfigError(f"on_bad_line={on_bad_line!r}: expected 'warn', 'skip', 'raise' or a "
                      "callable", argument="on_bad_line")


_HeaderHook = Callable[[str, int, bytes, bool], None]


class _Reader:
    """Lines -> samples. Lines with no numbers (comments, blank lines) go to
    on_header(file, line, text, cut), when given, in their place among the samples
    (cut: the line went on past text, the first MAX_LINE bytes of a long one).
    finite_matrix: a matrix-layout line with NaN or Inf is bad here (else the caller's
    calibrator refuses it)."""

    def __init__(self, source: Source, layout: str, quat_tol: Any,
                 on_bad_line: OnBadLine, on_header: Optional[_HeaderHook] = None,
                 finite_matrix: bool = True) -> None:
        if layout not in LAYOUTS:
            raise ConfigError(f"layout={layout!r}: expected one of "
                              f"{', '.join(map(repr, LAYOUTS))}", argument="layout")
        self.layout = layout
        self.tol = check_quat_tol(quat_tol)
        self.report = _reporter(on_bad_line)
        self.on_header = on_header
        self.finite_matrix = finite_matrix
        self.source = source
        self.name = "<stream>"
        #: sample lines by the layout of their count of numbers
        self.layout_counts = {name: 0 for name in LAYOUTS}

    def __iter__(self) -> Iterator[Tuple[int, Sample]]:
        lines, self.name, to_close = _open(self.source)
        # a byte stream's last line may lack its end; an iterable's items are lines
        whole_input = to_close is not None or hasattr(self.source, "read")
        try:
            for lineno, (line, ended, last) in enumerate(_with_last(_lines_of(lines)), 1):
                if lineno == 1 and line.startswith(b"\xef\xbb\xbf"):
                    line = line[3:]  # a byte-order mark, as the CLI's reader drops it
                long_line = len(line) > MAX_LINE
                cut = _cut_holds(line[:MAX_LINE], line[MAX_LINE:]) if long_line else "blank"
                if (whole_input and last and not ended
                        and (cut == "fields" or not _blank(line[:MAX_LINE]))):
                    _header_warning(self.name, lineno, "the last line has no line end: the "
                                    "input may have been cut short (the line is read as it is)")
                if long_line:
                    # blanks and comment have no length limit (a logger's long note after
                    # a sample, a line of padding, a long header): the first MAX_LINE
                    # bytes are read, as the CLI reads them
                    if cut == "fields":
                        self.report(self.name, lineno, f"line longer than {MAX_LINE} bytes", None)
                        continue
                    line = line[:MAX_LINE]
                    if cut == "comment" and _blank(line):
                        _header_warning(self.name, lineno, "a comment begins past the line "
                                        f"limit of {MAX_LINE} bytes: not read (were it a "
                                        "header, it is not seen)")
                        continue
                try:
                    values = _numbers(line, self.layout)
                    if values is None:
                        if self.on_header is not None:
                            self.on_header(self.name, lineno, line, long_line)
                        continue
                    self.layout_counts[self.layout] += 1
                    sample = _sample(values, self.layout, self.tol, self.finite_matrix)
                except _BadLine as e:
                    for name, count in LAYOUTS.items():
                        if e.found == count:
                            self.layout_counts[name] += 1
                    self.report(self.name, lineno, e.reason, e.code)
                    continue
                yield lineno, sample
        finally:
            if to_close is not None:
                to_close.close()


def _orthonormality_error(T: np.ndarray) -> float:
    """max |R^T R - I| of T's rotation block, summed in the CLI's order (tools/axxb.c
    orthonormality_error), so that its report prints the same digits."""
    e = 0.0
    for i in range(3):
        for j in range(3):
            d = -1.0 if i == j else 0.0
            for k in range(3):
                d += T[k, i] * T[k, j]
            e = max(e, abs(d))
    return e


def _refusal(e: InvalidInputError, a: np.ndarray, b: np.ndarray) -> str:
    """The report of a sample the calibrator refused, worded as build/axxb words it
    (tools/axxb.c push_sample): a rotation off by a little (up to 1e-3) says how far."""
    if e.code is None:
        return str(e)
    why = f"{e.argument}: {strerror(e.code)}"
    if e.code == lib.AXXB_ERR_NOT_ORTHONORMAL:
        off = _orthonormality_error(a if e.argument == "T_base_gripper" else b)
        if 0.0 < off <= 1e-3:
            why += (f" (off by {off:.2g}: rounding? a matrix printed with 6 decimals can be "
                    "1.7e-6 off, with 5 1.7e-5; --orthonormal-tol takes such)")
    return why


def _header_warning(file: str, line: int, text: str) -> None:
    # not a bad line (nothing is skipped), so on_bad_line does not apply
    warn_at_caller(StreamWarning(file, line, "warning: " + text))


class _MountChooser:
    """calibrate_file's mount, chosen as build/axxb chooses it: mount= when given; else
    the last "# mount:" header before the first sample the calibrator accepts (a line
    reported and skipped does not end the header), else eye-in-hand. A header naming no
    known mount, or contradicting the one chosen, gives a StreamWarning."""

    def __init__(self, requested: str) -> None:
        self.requested = requested  # "auto" or a mount
        self.header: Optional[Tuple[str, int]] = None  # (mount, line) of the one that counts
        self.in_use: Optional[str] = None  # final at the first accepted sample

    def header_line(self, file: str, line: int, text: bytes, cut: bool) -> None:
        m = _HEADER_MOUNT.match(text)
        if m is None:
            return
        word = m.group(1)
        if cut and m.end() == len(text):  # the word may go on past the bytes kept
            _header_warning(file, line, "the header's mount is cut at the line limit of "
                            f"{MAX_LINE} bytes; ignored")
            return
        mount = word.decode("ascii", errors="replace")
        if mount not in _MOUNTS:
            _header_warning(file, line, f"unknown mount '{_quote(word)}' in the header "
                            "(expected eye-in-hand or eye-to-hand); ignored")
        elif self.in_use is None and self.requested == "auto":
            if self.header is not None and self.header[0] != mount:
                _header_warning(file, line, f"the stream said {self.header[0]} (line "
                                f"{self.header[1]}), this header says {mount}; the later "
                                "one counts")
            self.header = (mount, line)
        elif mount != (self.in_use or self.requested):
            _header_warning(file, line, f"the stream says {mount}, the calibration runs "
                            f"{self.in_use or self.requested}")

    def final(self) -> str:
        """The mount, from now on."""
        if self.in_use is None:
            if self.requested != "auto":
                self.in_use = self.requested
            else:
                self.in_use = self.header[0] if self.header is not None else "eye-in-hand"
        return self.in_use


def read_stream(source: Source, layout: str = "quat", *, quat_tol: float = DEFAULT_QUAT_TOL,
                on_bad_line: OnBadLine = "warn") -> Iterator[Sample]:
    """An iterator over the samples (t, T_base_gripper, T_camera_target) of a pose stream.

    source is a path, an open file (binary, or text: see the module docstring for what
    text mode changes), or any iterable of lines (str or bytes). layout is "quat"
    (default), "rvec" or "matrix" (see the module docstring).
    Quaternions within quat_tol of unit norm are normalised, farther ones make the line
    bad. A bad line (wrong field count, a field that is not a number or out of range,
    NaN/Inf, a non-unit quaternion, a NUL byte, over 65536 bytes) is handled by
    on_bad_line: "warn" (default: StreamWarning "axxb: <file>:<line>: <reason>", then
    skip), "skip", "raise" (StreamError) or a callable f(file, line, reason).

    Comment lines, "# mount:" headers included, are skipped. Only the format is checked
    here (NaN and Inf included); whether a matrix of the matrix layout is a rigid
    transform is checked when the sample is pushed (calibrate_file reports such lines
    the same way, and as the CLI does a line whose first matrix is not rigid and whose
    second holds NaN: by the first).

    The arguments are checked at the call (ConfigError for a bad layout, quat_tol or
    on_bad_line); the source is opened and read as the samples are asked for.
    """
    reader = _Reader(source, layout, quat_tol, on_bad_line)  # checks the arguments now
    return (sample for _lineno, sample in reader)


def _warn_if_layout_looks_wrong(reader: _Reader) -> None:
    """The CLI's hint (tools/axxb.c, layout_hint) when no line had the layout's count of
    numbers: the layout that reads the most of the lines refused, if any does."""
    if reader.layout_counts[reader.layout]:
        return
    best = max(reader.layout_counts, key=lambda name: reader.layout_counts[name])
    n = reader.layout_counts[best]
    if n:
        warn_at_caller(ConfigWarning(
            f"no line had the {LAYOUTS[reader.layout]} numbers of layout={reader.layout!r}, "
            f"{n} had the {LAYOUTS[best]} of layout={best!r}: pass layout={best!r}"))


class _Recording:
    """The samples used, in two (N, 4, 4) arrays grown by doubling: 256 bytes a sample,
    as build/axxb --batch keeps them (a list of 4x4 arrays costs about 4x that)."""

    def __init__(self) -> None:
        # of any shape to a type checker: np.concatenate's result is (N, 4, 4) here too
        self._a: np.ndarray = np.empty((1024, 4, 4))
        self._b: np.ndarray = np.empty((1024, 4, 4))
        self._n = 0

    def add(self, a: np.ndarray, b: np.ndarray) -> None:
        if self._n == len(self._a):
            self._a = np.concatenate([self._a, np.empty_like(self._a)])
            self._b = np.concatenate([self._b, np.empty_like(self._b)])
        self._a[self._n] = a
        self._b[self._n] = b
        self._n += 1

    def arrays(self) -> Tuple[np.ndarray, np.ndarray]:
        return self._a[:self._n], self._b[:self._n]


def calibrate_file(source: Source, layout: str = "quat", *, mount: str = "auto",
                   quat_tol: float = DEFAULT_QUAT_TOL, on_bad_line: OnBadLine = "warn",
                   batch_refine: Optional[bool] = False, **config: Any) -> Estimate:
    """Run a pose stream through a Calibrator, as build/axxb does, and return the final
    estimate (check .ok: a stream with too few motions gives a placeholder).

    mount: "eye-in-hand", "eye-to-hand", or "auto" (default, as the CLI): the mount named
    by the last "# mount: eye-in-hand" or "# mount: eye-to-hand" header line before the
    first sample the calibrator accepts (bad lines before it do not end the header), else
    eye-in-hand. config: the other keywords of Calibrator (mode, alpha_deg, ...). layout,
    quat_tol and on_bad_line: as for read_stream. batch_refine=True: the final estimate
    refined over every sample used, as `build/axxb --batch` makes it (the same X bit for
    bit; see calibrate; fused mode, camera poses, known scale, else a ConfigError; it
    keeps the samples); None: where that applies; False (the default, as build/axxb):
    the online estimate.

    Lines that cannot be parsed, and samples that the calibrator rejects as bad data (a
    matrix that is not rigid, not orthonormal, ...), are reported through on_bad_line
    with their line number and skipped. The calibrator is unchanged by them, so a file
    with bad lines mixed in gives the same X, bit for bit, as the file without them.

    Mount headers that are not used give a StreamWarning, whatever on_bad_line says
    (they are no bad lines), worded as the CLI words them on stderr,
    "axxb: <file>:<line>: warning: ...": a value that is not exactly eye-in-hand or
    eye-to-hand (ignored); with mount="auto", a header before the first sample that
    names another mount than an earlier one (the later one counts); and a header that
    contradicts the mount in use (after the first sample, or any header when mount= is
    given). So does a change of the stream the change watch calls ("warning: the stream
    changed: ...", at the line of the sample that called it; a Calibrator says it as a
    ChangeWarning): the final estimate is then of the samples from segment_start on.
    """
    check_keywords("calibrate_file", config)
    batch_refine = batch_refine_wanted(batch_refine, config)
    if mount not in ("auto", *_MOUNTS):
        raise ConfigError(f"mount={mount!r}: expected 'auto', 'eye-in-hand' or 'eye-to-hand'",
                          argument="mount")
    # A bad keyword fails before any reading; the probe also checks the samples that come
    # before the mount is final, as the calibrator will (the mount does not change that).
    with warnings.catch_warnings():  # the calibrator proper says it, once
        warnings.simplefilter("ignore", ConfigWarning)
        probe = Calibrator(mount=_MOUNTS[0] if mount == "auto" else mount, **config)
    chooser = _MountChooser(mount)
    reader = _Reader(source, layout, quat_tol, on_bad_line, chooser.header_line,
                     finite_matrix=False)
    cal: Optional[Calibrator] = None
    report = reader.report

    def lost(file: str, line: int, reason: str, code: Optional[int]) -> None:
        # a skipped line is a sample lost to a chain of camera motions, as in the CLI
        if cal is not None:
            cal.chain_break()
        report(file, line, reason, code)

    reader.report = lost
    # the box (lo, hi) of the robot's positions used, for the unit check
    box: Optional[Tuple[np.ndarray, np.ndarray]] = None
    used = _Recording() if batch_refine else None  # the samples used, for batch_refine
    for lineno, (t, a, b) in reader:
        try:
            if cal is None:  # the mount is final at the first sample accepted
                probe._check_sample(a, b, t)
                cal = Calibrator(mount=chooser.final(), **config)
                # a change is said at its line, as the CLI says it (an instance attribute
                # over the method, on purpose)
                cal._change_said = lambda text, *_: _header_warning(  # type: ignore[method-assign]
                    reader.name, lineno, text)
            cal.push(a, b, t=t)
        except InvalidInputError as e:  # reported as the CLI words it
            report(reader.name, lineno, _refusal(e, a, b), e.code)  # the chain broke
            continue
        p = a[:3, 3]
        box = (p, p) if box is None else (np.minimum(box[0], p), np.maximum(box[1], p))
        if used is not None:
            used.add(a, b)
    if cal is None:
        cal = Calibrator(mount=chooser.final(), **config)
    _warn_if_layout_looks_wrong(reader)
    est = cal.refresh()
    if batch_refine and est.ok:
        assert used is not None
        a, b = used.arrays()
        since = (est.segment_start or 1) - 1  # one X and one Y: since the last change
        est = cal._refine_batch(a[since:], b[since:])
    if box is not None:
        warn_if_units_look_wrong(est, cal.config, float((box[1] - box[0]).max()))
    return est
