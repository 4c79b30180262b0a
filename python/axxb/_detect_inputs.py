"""The inputs of axxb.detect: camera intrinsics, the target's description, the robot log.

Intrinsics (load_camera) are read from any of:

- axxb's JSON (../shared/data/images/*/camera.json):
  {"model": "pinhole", "width": 640, "height": 480, "fx": .., "fy": .., "cx": .., "cy": ..,
   "dist": [k1, k2, p1, p2, k3]}            (model, width, height, dist, skew optional;
  "distortion" is another name of "dist"; "description", "comment" and "name" free text;
  any other key is refused: a misnamed distortion would be a camera without one)
- OpenCV FileStorage (YAML beginning "%YAML:1.0", XML, or JSON) with camera_matrix and
  distortion_coefficients, and optionally image_width and image_height, as OpenCV's
  calibration sample writes it (its fisheye_model: 1 is refused);
- a ROS camera_info YAML: the calibration file of camera_calibration_parsers
  (image_width, image_height, camera_matrix: {rows, cols, data}, distortion_model,
  distortion_coefficients: {..., data}) or the message as `topic echo` prints it
  (width, height, distortion_model, K/k, D/d). Only K and D are used: the images are
  taken as the camera delivered them, not rectified.
In these two layouts, whose other keys are not checked, a key naming a distortion that
is not the one read ("distCoeffs", "distortion") is refused. In every layout, so are a
key twice in one mapping, two layouts in one file (camera_matrix and K, K and k), an
OpenCV matrix of intrinsics or distortion whose dt is not f or d, a NUL in an OpenCV
file and nesting deeper than 64 (docs/detect.md).

Distortion is OpenCV's model (k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tx ty]]]]: 0, 4, 5,
8, 12 or 14 numbers); ROS's "plumb_bob" and "rational_polynomial" are that model.
Fisheye ("equidistant") intrinsics are refused rather than misread.

Targets (load_target) are JSON objects, described in docs/detect.md and TARGET_SCHEMA.
The robot log (read_robot) has one line an image: "image-name x y z qx qy qz qw", the
robot's T_base_gripper in metres with the quaternion in ROS order; '#' starts a comment.
"""
from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from ._detect_errors import InputFileError
from ._arrays import DECIMAL_SYNTAX, real_scalar
from ._tf import check_quat_tol, from_quat
from ._fielddoc import documented

__all__ = ["Camera", "Target", "RobotLine", "TARGET_TYPES", "TARGET_SCHEMA", "load_camera",
           "load_target", "read_robot", "parse_robot_line"]

PathLike = Union[str, "os.PathLike[str]"]

# ---------------------------------------------------------------------------------------
# A YAML subset, enough for ROS camera_info files and messages: block mappings and
# sequences, flow sequences and mappings (over several lines too), plain and quoted
# scalars, comments, tags (ignored) and a first document. PyYAML is not a dependency of
# the package, and OpenCV's own YAML reader refuses ROS's files.


class _YamlError(Exception):
    def __init__(self, line: int, message: str) -> None:
        super().__init__(message)
        self.line = line
        self.message = message


_LINE_BREAK = re.compile(r"\r\n|\r|\n")


def _lines(text: str) -> List[str]:
    """The lines of a text, split at \\n, \\r\\n and \\r only, as YAML 1.2 splits
    them: str.splitlines also splits at \\x0b, \\x0c, \\x1c-\\x1e, \\x85, \\u2028 and
    \\u2029, which made two lines of one (and shifted every later line number)."""
    out = _LINE_BREAK.split(text)
    if out and out[-1] == "":  # the text's last line break ends a line, opens none
        out.pop()
    return out


def _strip_comment(s: str) -> str:
    quote = ""
    for i, c in enumerate(s):
        if quote:
            if c == quote:
                quote = ""
        elif c in "'\"":
            quote = c
        elif c == "#" and (i == 0 or s[i - 1] in " \t"):
            return s[:i].rstrip()
    return s.rstrip()


def _scalar(tok: str) -> Any:
    tok = tok.strip()
    while tok.startswith("!"):  # a tag: !!opencv-matrix, !!float, ...
        parts = tok.split(None, 1)
        tok = parts[1] if len(parts) > 1 else ""
    if len(tok) >= 2 and tok[0] == tok[-1] and tok[0] in "'\"":
        return tok[1:-1]
    low = tok.lower()
    if low in ("", "~", "null"):
        return None
    if low == "true":
        return True
    if low == "false":
        return False
    # ASCII decimals only, as in the robot log: int() and float() also took "3_25.5" and
    # Arabic-Indic or full-width digits
    if _INTEGER.fullmatch(tok):
        try:
            return int(tok)
        except ValueError:  # beyond Python's 4300 digits: read as a float, infinite
            pass
    f = decimal(tok)
    return tok if f is None else f


_INTEGER = re.compile(r"[+-]?[0-9]+")


def _flow(text: str, line: int) -> Any:
    """A flow collection ([...] or {...}) of scalars and nested collections."""
    pos = 0

    def value() -> Any:
        nonlocal pos
        while pos < len(text) and text[pos] in " \t":
            pos += 1
        if pos < len(text) and text[pos] in "[{":
            start = pos
            close = "]" if text[pos] == "[" else "}"
            is_map = text[pos] == "{"
            pos += 1
            items: List[Any] = []
            entries: Dict[str, Any] = {}
            while True:
                while pos < len(text) and text[pos] in " \t,":
                    pos += 1
                if pos >= len(text):
                    raise _YamlError(line, f"unclosed '{text[start]}'")
                if text[pos] == close:
                    pos += 1
                    return entries if is_map else items
                if text[pos] in "]}":  # read as an empty item, it would be read forever
                    raise _YamlError(line, f"mismatched bracket: the '{text[start]}' of "
                                           f"{_short(text[start:pos + 1])} is closed by "
                                           f"'{text[pos]}'")
                if is_map:
                    k = scalar_token(":")
                    if pos >= len(text) or text[pos] != ":":
                        raise _YamlError(line, "expected ':' in a flow mapping")
                    pos += 1
                    if str(k) in entries:
                        raise _YamlError(line, f"duplicate key {_short(str(k))}")
                    entries[str(k)] = value()
                else:
                    items.append(value())
        return scalar_token("")

    def scalar_token(extra: str) -> Any:
        nonlocal pos
        while pos < len(text) and text[pos] in " \t":
            pos += 1
        if pos < len(text) and text[pos] in "'\"":
            q = text[pos]
            end = text.find(q, pos + 1)
            if end < 0:
                raise _YamlError(line, "unclosed quote")
            tok = text[pos:end + 1]
            pos = end + 1
            return _scalar(tok)
        start = pos
        while pos < len(text) and text[pos] not in ",]}" + extra:
            pos += 1
        return _scalar(text[start:pos])

    out = value()
    if text[pos:].strip():
        raise _YamlError(line, f"unexpected text after a flow collection: {text[pos:].strip()!r}")
    return out


def _depth(s: str, depth: int = 0, quote: str = "") -> Tuple[int, str]:
    """The bracket depth and the open quote after s, from those before it: carried from
    line to line, so that a flow collection over many lines is scanned once (scanned
    whole at each line it was quadratic: 45 s for 20,000 lines)."""
    for c in s:
        if quote:
            if c == quote:
                quote = ""
        elif c in "'\"":
            quote = c
        elif c in "[{":
            depth += 1
        elif c in "]}":
            depth -= 1
    return depth, quote


# A block mapping's "key: value": the key quoted, or plain and greedy (then stripped: a
# lazy one followed by \s* backtracked quadratically over a long line of spaces without a
# colon).
_KEY_VALUE = re.compile(r"""^("[^"]*"\s*|'[^']*'\s*|[^:'"]+):(?:\s+|$)(.*)$""")


def _flow_value(s: str) -> str:
    """The flow collection that a line's value (after "key:" or "- ", and tags) begins,
    or "" when the value is no flow: the brackets of a plain scalar are text (a
    "camera_name: cam[0" that opened a flow swallowed every line after it)."""
    v = s
    if not s.startswith(("[", "{")):
        if s == "-" or s.startswith("- "):
            v = s[1:]
        else:
            m = _KEY_VALUE.match(s)
            v = m.group(2) if m else ""
    v = v.strip()
    while v.startswith("!"):
        parts = v.split(None, 1)
        v = parts[1] if len(parts) > 1 else ""
    return v if v.startswith(("[", "{")) else ""


def parse_yaml(text: str) -> Any:
    """The first document of a YAML text in the subset above, as dicts, lists and
    scalars. Raises _YamlError(line, message) on what it does not read."""
    lines: List[Tuple[int, int, str]] = []  # (line number, indent, content)
    seen = False
    for no, raw in enumerate(_lines(text), 1):
        if "\t" in raw[:len(raw) - len(raw.lstrip())]:
            raise _YamlError(no, "tab in indentation")
        s = _strip_comment(raw)
        if not s.strip():
            continue
        if s.startswith("%"):
            continue
        if s.strip() in ("---", "..."):
            if seen:
                break
            continue
        seen = True
        lines.append((no, len(s) - len(s.lstrip(" ")), s.strip()))

    # flow collections spread over lines are joined first
    joined: List[Tuple[int, int, str]] = []
    i = 0
    while i < len(lines):
        no, ind, s = lines[i]
        depth, quote = _depth(_flow_value(s))
        parts = [s]
        while depth > 0 and i + 1 < len(lines):
            i += 1
            parts.append(lines[i][2])
            depth, quote = _depth(" " + lines[i][2], depth, quote)
        joined.append((no, ind, " ".join(parts)))
        i += 1
    lines = joined

    def split_key(s: str, no: int) -> Tuple[str, str]:
        m = _KEY_VALUE.match(s)
        if not m:
            raise _YamlError(no, f"expected 'key: value', found {_short(s)}")
        return str(_scalar(m.group(1))), m.group(2)

    def inline(rest: str, no: int) -> Any:
        r = rest.strip()
        while r.startswith("!"):
            parts = r.split(None, 1)
            r = parts[1] if len(parts) > 1 else ""
        if r.startswith(("[", "{")):
            return _flow(r, no)
        if r.startswith(("|", ">")):
            raise _YamlError(no, "block scalars are not supported")
        return _scalar(r)

    def block(i: int, ind: int) -> Tuple[Any, int]:
        no, _, s = lines[i]
        if s == "-" or s.startswith("- "):
            items: List[Any] = []
            while i < len(lines) and lines[i][1] == ind and (lines[i][2] == "-"
                                                              or lines[i][2].startswith("- ")):
                no, _, s = lines[i]
                rest = s[1:].strip()
                i += 1
                if not rest or (rest.startswith("!") and len(rest.split()) == 1):
                    if i < len(lines) and lines[i][1] > ind:
                        v, i = block(i, lines[i][1])
                    else:
                        v = None
                elif re.match(r"""^("[^"]*"\s*|'[^']*'\s*|[^:'"\[{]+):(\s|$)""", rest):
                    raise _YamlError(no, "mappings inside a block sequence are not supported")
                else:
                    v = inline(rest, no)
                items.append(v)
            return items, i
        out: Dict[str, Any] = {}
        while i < len(lines) and lines[i][1] == ind:
            no, _, s = lines[i]
            if s == "-" or s.startswith("- "):
                raise _YamlError(no, "a sequence item where a key was expected")
            key, rest = split_key(s, no)
            if key in out:  # the last would win, silently; OpenCV's reader takes the first
                raise _YamlError(no, f"duplicate key {_short(key)}")
            i += 1
            if rest.strip() and not (rest.strip().startswith("!") and len(rest.split()) == 1):
                out[key] = inline(rest, no)
            elif i < len(lines) and lines[i][1] > ind:
                out[key], i = block(i, lines[i][1])
            elif i < len(lines) and lines[i][1] == ind and (lines[i][2] == "-"
                                                             or lines[i][2].startswith("- ")):
                out[key], i = block(i, ind)  # "key:\n- a\n- b", as ROS 2 prints lists
            else:
                out[key] = None
        return out, i

    if not lines:
        return None
    value, i = block(0, lines[0][1])
    if i < len(lines):
        raise _YamlError(lines[i][0], "bad indentation")
    return value


# ---------------------------------------------------------------------------------------
# Intrinsics


@documented
@dataclass(frozen=True)
class Camera:
    """Pinhole intrinsics: K (3x3 float64, [[fx s cx] [0 fy cy] [0 0 1]]; the skew s is
    applied, though OpenCV's own solvers ignore it), dist (OpenCV's distortion
    coefficients, float64 of 0, 4, 5, 8, 12 or 14), and the image size they are for,
    when known (width, height; None otherwise). source names the file they came from."""

    K: np.ndarray
    dist: np.ndarray
    width: Optional[int] = None
    height: Optional[int] = None
    source: str = "<camera>"

    @classmethod
    def from_file(cls, path: PathLike) -> "Camera":
        """load_camera(path)."""
        return load_camera(path)

    @classmethod
    def from_matrix(cls, K: Any, dist: Any = (), width: Optional[int] = None,
                    height: Optional[int] = None) -> "Camera":
        """Intrinsics from a 3x3 camera matrix and OpenCV distortion coefficients."""
        return _make_camera(K, dist, width, height, "<camera>")


_DIST_SIZES = (0, 4, 5, 8, 12, 14)


def _fail(path: Optional[str], msg: str, line: Optional[int] = None) -> InputFileError:
    return InputFileError(msg, path=path, line=line)


def _short(v: Any, limit: int = 40) -> str:
    text = repr(v)  # a 400-digit integer: the message needs its first digits
    return text if len(text) <= limit else text[:limit] + "..."


def _real(v: Any) -> Optional[float]:
    """v as a finite float when it is a real number (an int, a float, a numpy scalar);
    None for a bool, a string, None, NaN, an infinity or an int beyond the doubles. A
    string is refused rather than parsed, as everywhere in the package: "fx": "607" is
    a file written wrong, not a number."""
    f = real_scalar(v)
    return f if f is not None and math.isfinite(f) else None


def _number_key(d: Mapping[str, Any], key: str, path: str) -> float:
    """d[key], a finite number, or InputFileError naming the file and the key."""
    v = _real(d[key])
    if v is None:
        raise _fail(path, f"{key} {_short(d[key])}: expected a finite number")
    return v


def _numbers(v: Any, what: str, path: str) -> List[float]:
    """A list (nested lists too) of finite numbers, flattened, or InputFileError naming
    what. Checked element by element: numpy would read [true, 0] as [1.0, 0.0] and
    "1e400" as infinity without a word."""
    out: List[float] = []

    def walk(x: Any) -> None:
        if isinstance(x, (list, tuple)):
            for y in x:
                walk(y)
            return
        f = _real(x)
        if f is None:
            bad = "NaN or infinity" if isinstance(x, float) else _short(x)
            raise _fail(path, f"{what} holds {bad}: expected finite numbers")
        out.append(f)

    walk(v)
    return out


# OpenCV's images are int-sized: a larger "width" is a file written wrong.
_MAX_IMAGE_SIDE = 2 ** 31 - 1


def _pixels(v: Any, key: str, path: str) -> Optional[int]:
    """An image width or height: a whole number of pixels, None when unknown (absent,
    null, or 0 as ROS writes it)."""
    if v is None:
        return None
    f = _real(v)
    if f is None or f != int(f) or not 0 <= f <= _MAX_IMAGE_SIDE:
        raise _fail(path, f"{key} {_short(v)} is not a whole number of pixels")
    return int(f) or None


def _make_camera(K: Any, dist: Any, width: Any, height: Any, path: str,
                 keys: Tuple[str, str, str, str] = ("K", "dist", "width", "height")) -> Camera:
    """A checked Camera; keys name K, dist, width and height in the file's own words."""
    try:
        Km = np.array(K, dtype=np.float64).reshape(3, 3)
    except (TypeError, ValueError, OverflowError):
        raise _fail(path, f"{keys[0]}: the camera matrix is not 3x3 numbers") from None
    try:
        d = np.array([] if dist is None else dist, dtype=np.float64).ravel()
    except (TypeError, ValueError, OverflowError):
        raise _fail(path, f"{keys[1]}: the distortion coefficients are not numbers") from None
    if not np.isfinite(Km).all():
        raise _fail(path, f"{keys[0]}: the camera matrix holds NaN or infinity")
    if not np.isfinite(d).all():
        raise _fail(path, f"{keys[1]}: the distortion coefficients hold NaN or infinity")
    if not (Km[0, 0] > 0 and Km[1, 1] > 0):
        raise _fail(path, f"fx and fy must be > 0 (fx {Km[0, 0]:g}, fy {Km[1, 1]:g})")
    if Km[1, 0] != 0 or Km[2, 0] != 0 or Km[2, 1] != 0 or Km[2, 2] != 1:
        raise _fail(path, f"{keys[0]}: the camera matrix is not [[fx s cx] [0 fy cy] [0 0 1]]")
    if d.size not in _DIST_SIZES:
        raise _fail(path, f"{keys[1]}: {d.size} distortion coefficients: OpenCV's model takes "
                          "0, 4, 5, 8, 12 or 14")
    w = _pixels(width, keys[2], path)
    h = _pixels(height, keys[3], path)
    Km.flags.writeable = False
    d.flags.writeable = False
    return Camera(Km, d, w, h, path)


def _listed(v: Any) -> Any:
    """v, with a numpy array (a mapping a program builds) as the nested lists a file
    gives."""
    return v.tolist() if isinstance(v, np.ndarray) else v


def _matrix(v: Any, rows: int, cols: int, what: str, path: str) -> np.ndarray:
    """A matrix from a {rows, cols, data} mapping (rows and cols checked when given), a
    nested list or a flat list (rows, cols 0: any size)."""
    if isinstance(v, Mapping):
        if "data" not in v:
            raise _fail(path, f"{what}: a mapping without 'data'")
        data = _listed(v["data"])
    else:
        data = _listed(v)
    if not isinstance(data, (list, tuple)):
        raise _fail(path, f"{what}: not a list of numbers")
    a = np.array(_numbers(data, what, path), dtype=np.float64)
    if isinstance(v, Mapping) and "rows" in v and "cols" in v:
        r, c = v["rows"], v["cols"]
        sized = isinstance(r, int) and isinstance(c, int) and r * c == a.size
        if not sized or (rows and cols and (r, c) != (rows, cols)):
            raise _fail(path, f"{what}: rows {_short(r)}, cols {_short(c)} for {a.size} "
                              "numbers" + (f", expected {rows} x {cols}" if rows else ""))
    if rows and cols and a.size != rows * cols:
        raise _fail(path, f"{what}: {a.size} numbers, expected {rows * cols}")
    return a


#: Keys of free text that a camera or target JSON may have beside its own.
_FREE_TEXT = ("description", "comment", "name")


def _check_keys(d: Mapping[str, Any], known: Tuple[str, ...], what: str,
                path: Optional[str]) -> None:
    """InputFileError naming every key of d that is neither known nor free text (a key
    misspelt is a value dropped without a word: a distortion given as "dist_coeffs" was
    a camera without distortion), and the keys that are; free text must be text."""
    unknown = [k for k in d if k not in known and k not in _FREE_TEXT]
    if unknown:
        raise _fail(path, f"unknown key{'s' if len(unknown) > 1 else ''} "
                          f"{', '.join(_short(k) for k in unknown)} for {what} (expected "
                          f"{', '.join(known)}; free text: {', '.join(_FREE_TEXT)})")
    for k in _FREE_TEXT:
        if k in d and not isinstance(d[k], str):
            # free text is text: a number or an object there is a file written wrong
            raise _fail(path, f"{k} {_short(d[k])}: expected text (a JSON string)")


#: The keys of axxb's camera JSON ("distortion" is another name of "dist").
_CAMERA_JSON_KEYS = ("fx", "fy", "cx", "cy", "model", "width", "height", "dist", "distortion",
                     "skew")


# What a distortion is called (dist, D, distCoeffs, distortion_coefficients, ...), and
# not "working_distance".
_DISTORTION_NAME = re.compile(r"d|(camera_?)?dist(ortion)?_?(coef+(icient)?s?|params?|"
                              r"parameters?|vec(tor)?)?", re.IGNORECASE)


def _distortion_key(d: Mapping[str, Any], read: Tuple[str, ...], path: str) -> Optional[str]:
    """Which of the keys read holds the distortion, or None. Another key naming a
    distortion would be dropped without a word (OpenCV's and ROS's layouts have other
    keys beside, which are not checked), and so would one of two keys read: both are
    refused."""
    given = [k for k in read if k in d]
    other = [k for k in d if isinstance(k, str) and k not in read
             and _DISTORTION_NAME.fullmatch(k)]
    if len(given) > 1 or other:
        raise _fail(path, f"distortion given as {', '.join(_short(k) for k in given + other)}: "
                          f"this layout reads one of {', '.join(read)}")
    return given[0] if given else None


def _check_model(model: Any, path: str) -> None:
    if model is None:
        return
    m = str(model).lower()
    if m in ("plumb_bob", "rational_polynomial", "pinhole", "opencv", "radtan", ""):
        return
    if m in ("equidistant", "fisheye", "kannala_brandt"):
        raise _fail(path, f"distortion model {model!r} (fisheye) is not supported: "
                          "undistort the images first, or give pinhole intrinsics")
    raise _fail(path, f"distortion model {model!r} is not supported (expected plumb_bob "
                      "or rational_polynomial, OpenCV's model)")


def camera_from_mapping(d: Any, path: str = "<camera>") -> Camera:
    """Intrinsics from a mapping in any of the layouts that load_camera reads."""
    if not isinstance(d, Mapping):
        raise _fail(path, "not a mapping of intrinsics")
    layouts = [k for k in ("fx", "camera_matrix", "K", "k") if k in d]
    if len(layouts) > 1:  # one would be read, the other dropped without a word
        raise _fail(path, f"intrinsics given twice, as {' and '.join(layouts)}: a file "
                          "holds one layout")
    if "fx" in d:  # axxb's JSON
        _check_keys(d, _CAMERA_JSON_KEYS, "axxb's camera JSON", path)
        model = d.get("model", "pinhole")
        if str(model).lower() != "pinhole":
            raise _fail(path, f"model {model!r} is not supported (expected \"pinhole\")")
        for k in ("fx", "fy", "cx", "cy"):
            if k not in d:
                raise _fail(path, f"missing key {k!r} (fx, fy, cx, cy are needed)")
        fx, fy, cx, cy = (_number_key(d, k, path) for k in ("fx", "fy", "cx", "cy"))
        skew = _number_key(d, "skew", path) if "skew" in d else 0.0
        dkey = _distortion_key(d, ("dist", "distortion"), path) or "dist"
        dist = _listed(d.get(dkey))
        if dist is not None and not isinstance(dist, (list, tuple)):
            raise _fail(path, f"{dkey} {_short(dist)}: expected a list of numbers")
        if dist is not None and any(isinstance(x, (list, tuple)) for x in dist):
            raise _fail(path, f"{dkey}: expected a flat list [k1, k2, p1, p2, ...]")
        dist = _numbers([] if dist is None else dist, dkey, path)
        return _make_camera([[fx, skew, cx], [0, fy, cy], [0, 0, 1]], dist, d.get("width"),
                            d.get("height"), path, ("fx, fy, cx, cy", dkey, "width", "height"))
    if "camera_matrix" in d:  # OpenCV's calibration output, ROS's calibration file
        _check_model(d.get("distortion_model"), path)
        if d.get("fisheye_model"):  # OpenCV's sample, calibrated with -fisheye
            raise _fail(path, f"fisheye_model {_short(d['fisheye_model'])}: fisheye intrinsics "
                              "are not supported: undistort the images first, or give "
                              "pinhole intrinsics")
        K = _matrix(d["camera_matrix"], 3, 3, "camera_matrix", path)
        dk = _distortion_key(d, ("distortion_coefficients", "dist_coeffs"), path) or \
            "distortion_coefficients"
        dist = _matrix(d[dk], 0, 0, dk, path) if d.get(dk) is not None else ()
        return _make_camera(K, dist, d.get("image_width"), d.get("image_height"), path,
                            ("camera_matrix", dk, "image_width", "image_height"))
    for k, dk in (("K", "D"), ("k", "d")):  # sensor_msgs/CameraInfo as echoed
        if k in d:
            _check_model(d.get("distortion_model"), path)
            K = _matrix(d[k], 3, 3, k, path)
            dk = _distortion_key(d, ("D", "d"), path) or dk
            dist = d.get(dk)
            return _make_camera(K, _matrix([] if dist is None else dist, 0, 0, dk, path),
                                d.get("width"),
                                d.get("height"), path, (k, dk, "width", "height"))
    raise _fail(path, "no intrinsics found: expected fx/fy/cx/cy (axxb JSON), camera_matrix "
                      "(OpenCV or ROS calibration file) or K (ROS camera_info)")


#: How deep an OpenCV FileStorage file may nest its collections (a camera file nests 3):
#: cv2.FileStorage's parser recurses without a limit, and crashes the process (SIGSEGV)
#: on a YAML flow or an XML element nested some 50,000 deep.
_MAX_NESTING = 64
_FLOW_MARK = re.compile(r"""[\[\]{}"'#\n]""")


def _flow_nesting(text: str) -> int:
    """The deepest nesting of [ and { in a YAML text, brackets in quoted scalars and
    comments not counted (a quote starts a scalar after a space, a line's start or one of
    :[{,- only: "don't" is no quote). Linear: one pass over the marks alone."""
    depth = deepest = 0
    quote = ""
    comment = False
    for m in _FLOW_MARK.finditer(text):
        c, i = m.group(), m.start()
        if comment:
            comment = c != "\n"
        elif quote:
            if c == quote and not (c == '"' and _escaped(text, i)):
                quote = ""
        elif c in "'\"":
            if i == 0 or text[i - 1] in " \t\n:[{,-":
                quote = c
        elif c == "#":
            comment = i == 0 or text[i - 1] in " \t\n"
        elif c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth -= 1
    return deepest


def _escaped(text: str, i: int) -> bool:
    """Whether text[i] follows an odd run of backslashes."""
    j = i
    while j > 0 and text[j - 1] == "\\":
        j -= 1
    return (i - j) % 2 == 1


def _xml_nesting(text: str) -> int:
    """The deepest nesting of XML elements; comments, CDATA, <?...?> and <!...> not
    counted. Linear: each find starts where the last ended."""
    depth = deepest = 0
    pos = 0
    while True:
        pos = text.find("<", pos)
        if pos < 0:
            return deepest
        for start, end in (("<!--", "-->"), ("<![CDATA[", "]]>")):
            if text.startswith(start, pos):
                close = text.find(end, pos + len(start))
                break
        else:
            end = ">"
            close = text.find(">", pos + 1)
            if close >= 0 and text[pos + 1] not in "?!":
                if text[pos + 1] == "/":
                    depth -= 1
                elif text[close - 1] != "/":
                    depth += 1
                    deepest = max(deepest, depth)
        if close < 0:
            return deepest
        pos = close + len(end)


#: The keys of the layouts that hold intrinsics or a distortion, as matrices.
_INTRINSICS_KEYS = ("camera_matrix", "distortion_coefficients", "dist_coeffs", "K", "k",
                    "D", "d")


def _filestorage(path: str, text: str) -> Any:
    """An OpenCV FileStorage file (YAML 1.0, XML, JSON) as dicts and lists; text is the
    file's text, checked before OpenCV reads it."""
    import cv2

    nul = text.find("\0")
    if nul >= 0:  # OpenCV's reader stops there: what follows (a distortion) was dropped
        raise _fail(path, "a NUL character: not a text file", text.count("\n", 0, nul) + 1)
    xml = text.lstrip().startswith("<")
    deepest = _xml_nesting(text) if xml else _flow_nesting(text)
    if deepest > _MAX_NESTING:
        what = "XML elements" if xml else "[ and {"
        raise _fail(path, f"nested too deeply ({what} {deepest} deep; a camera file needs "
                          f"a few levels, OpenCV's reader crashes on thousands; at most "
                          f"{_MAX_NESTING})")
    try:
        # the text checked, from memory: without the UTF-8 BOM that OpenCV would refuse
        # as "Invalid or unsupported syntax" at line 1
        fs = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
    except (cv2.error, SystemError) as e:  # a parse error comes as SystemError too
        msg = _cv_message(e)
        if re.match(r"\(\d+\)", msg):  # "(6): Incorrect indentation", read from memory
            msg = path + msg
        raise _fail(path, f"OpenCV FileStorage cannot read it ({msg})") from None

    def matrix(n: Any, where: str) -> Dict[str, Any]:
        rows, cols, data = n.getNode("rows"), n.getNode("cols"), n.getNode("data")
        dt = n.getNode("dt")
        dt = dt.string() if dt.isString() else None
        if where in _INTRINSICS_KEYS and dt not in ("f", "d"):
            # OpenCV reads the numbers as that type: 605.1 as u is 255, as i 605
            raise _fail(path, f"{where}: an opencv-matrix of dt {_short(dt)}: its numbers "
                              "would be rounded or saturated (expected dt f or d)")
        if rows.isInt() and cols.isInt() and data.isSeq():
            r, c = int(rows.real()), int(cols.real())
            if r * c > data.size():  # else OpenCV allocates r * c first: 10^10 for one
                raise _fail(path, f"{where}: an opencv-matrix of rows {r}, cols {c} for "
                                  f"{data.size()} numbers")
        try:
            m = n.mat()
        except (cv2.error, SystemError) as e:
            raise _fail(path, f"{where}: OpenCV cannot read the opencv-matrix "
                              f"({_cv_message(e)})") from None
        return {"data": np.asarray(m, dtype=np.float64).ravel().tolist()}

    def conv(n: Any, where: str = "") -> Any:
        if n.isMap():
            keys = n.keys()
            if len(set(keys)) < len(keys):  # OpenCV's getNode takes the first of them
                twice = next(k for i, k in enumerate(keys) if k in keys[:i])
                raise _fail(path, f"duplicate key {_short(twice)}"
                                  + (f" in {where}" if where else ""))
            if "dt" in keys and "data" in keys:
                return matrix(n, where or "the file")
            return {k: conv(n.getNode(k), f"{where}.{k}" if where else k) for k in keys}
        if n.isSeq():
            return [conv(n.at(i), f"{where}[{i}]") for i in range(n.size())]
        if n.isInt():
            return int(n.real())
        if n.isReal():
            return n.real()
        if n.isString():
            return n.string()
        return None

    try:
        return conv(fs.root())
    except RecursionError:  # beyond Python's stack, within the limit above: not a camera
        raise _fail(path, "nested too deeply") from None
    finally:
        fs.release()


def _cv_message(e: BaseException) -> str:
    """OpenCV's own message of a cv2.error (or of the SystemError cv2.FileStorage raises,
    whose cause it is): "calib.yaml(6): Incorrect indentation", not "returned a result
    with an exception set"."""
    if isinstance(e, SystemError) and e.__cause__ is not None:
        e = e.__cause__
    text = " ".join(str(e).split())
    m = re.search(r"error: \(-?\d+:([^)]*)\) (.*?)(?: in function '(.*)')?$", text)
    if not m:
        return text or "cannot parse"
    if m.group(1) == "Parsing error" and m.group(3):  # the message is the "function"
        return m.group(3)
    return m.group(2)


def _read_text(path: str, what: str) -> str:
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise _fail(path, f"cannot read the {what} file ({e.strerror})") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise _fail(path, f"the {what} file is not UTF-8 text") from None


class _DuplicateKey(Exception):
    pass


def _unique_keys(pairs: List[Tuple[str, Any]]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise _DuplicateKey(k)
        out[k] = v
    return out


def _json(text: str, path: Optional[str]) -> Any:
    """json.loads, or InputFileError naming the file (path None: a JSON text given)."""
    try:
        return json.loads(text, object_pairs_hook=_unique_keys)
    except _DuplicateKey as e:  # json.loads keeps the last, OpenCV's reader the first
        raise _fail(path, f"invalid JSON: duplicate key {_short(e.args[0])}") from None
    except json.JSONDecodeError as e:
        raise _fail(path, f"invalid JSON: {e.msg}", e.lineno if path else None) from None
    except ValueError as e:  # an integer of more than 4300 digits (Python's own limit)
        raise _fail(path, f"invalid JSON: {str(e).split(':')[0]}") from None
    except RecursionError:  # nested deeper than Python's stack: no camera or target is
        raise _fail(path, "invalid JSON: nested too deeply") from None


def _read_mapping(path: str, what: str) -> Any:
    text = _read_text(path, what)
    head = text.lstrip()
    if head.startswith("%YAML:") or head.startswith("<?xml") or head.startswith("<opencv"):
        return _filestorage(path, text)  # OpenCV's own writer: read by OpenCV's own reader
    if head.startswith("{") or head.startswith("["):
        return _json(text, path)
    try:
        return parse_yaml(text)
    except _YamlError as e:
        raise _fail(path, f"cannot read it as YAML: {e.message}", e.line) from None
    except RecursionError:
        raise _fail(path, "cannot read it as YAML: nested too deeply") from None


def load_camera(source: Union[PathLike, Mapping[str, Any], Camera]) -> Camera:
    """Intrinsics from a file: axxb's camera.json, OpenCV FileStorage (camera_matrix,
    distortion_coefficients), or ROS camera_info YAML (see the module docstring); or
    from a mapping in any of those layouts; a Camera is returned as it is (so that
    every function taking a camera takes all three, as load_target does for targets).
    Raises InputFileError naming the file when it cannot be used."""
    if isinstance(source, Camera):
        return source
    if isinstance(source, Mapping):
        return camera_from_mapping(source, "<camera>")
    p = os.fspath(source)
    return camera_from_mapping(_read_mapping(p, "camera"), p)


# ---------------------------------------------------------------------------------------
# Targets

#: The target types and, for each, its keys: (required, optional).
TARGET_TYPES: Dict[str, Tuple[Tuple[str, ...], Tuple[str, ...]]] = {
    "chessboard": (("inner_corners", "square_m"), ("detector",)),
    "charuco": (("squares", "square_m", "marker_m", "dictionary"), ("legacy", "min_corners")),
    "aruco": (("dictionary", "size_m"), ("id",)),
    "apriltag": (("family", "size_m"), ("id",)),
}

#: The target JSON, documented (also in docs/detect.md).
TARGET_SCHEMA = """\
{"type": "chessboard", "inner_corners": [COLS, ROWS], "square_m": S
  [, "detector": "classic" | "sb"]}
    COLS x ROWS inner corners (OpenCV's patternSize, 3 or more each), squares S metres
    wide.
    Frame: origin at a corner of the inner grid, x along COLS, y along ROWS, z into the
    board. With COLS + ROWS odd the board is not symmetric under a half turn, and the
    origin is put at the corner whose square (diagonally outward) is dark; with COLS +
    ROWS even it is wherever OpenCV's detector starts (ambiguous: avoid such boards).
{"type": "charuco", "squares": [COLS, ROWS], "square_m": S, "marker_m": M,
  "dictionary": "DICT_5X5_100" [, "legacy": false] [, "min_corners": 6]}
    COLS x ROWS squares (cv2.aruco.CharucoBoard's size, 3 or more each), squares S and
    markers M metres wide; legacy: true for a board printed with OpenCV's legacy
    pattern (what OpenCV before 4.6 printed for an even number of rows;
    setLegacyPattern(true)), false (the default) for one printed by 4.6 or later.
    Frame: OpenCV's CharucoBoard frame.
    Partial views are used when at least min_corners corners are seen (4 to the board's
    (COLS - 1) x (ROWS - 1); default 6, or all of a smaller board's).
{"type": "aruco", "dictionary": "DICT_4X4_50", "size_m": S [, "id": N]}
{"type": "apriltag", "family": "36h11", "size_m": S [, "id": N]}
    One square marker, S metres along the black outer edge. Without "id" the image must
    show exactly one marker of the dictionary. Frame: OpenCV's marker frame, origin at
    the centre, x to the right, y up, z out of the marker (ViSP's AprilTag frame is this
    one turned 180 degrees about z). Families: 16h5, 25h9, 36h10, 36h11 (a "tag" prefix
    is fine). Dictionaries: cv2.aruco's DICT_* names (the prefix is optional). An id
    beyond the dictionary, or a ChArUco board with more markers (COLS * ROWS // 2) than
    its dictionary has, is refused: no image can show it.
Keys "description", "comment" and "name" are free text (strings); any other key is an
error.
"""


@documented
@dataclass(frozen=True)
class Target:
    """A calibration target: type ("chessboard", "charuco", "aruco", "apriltag") and its
    parameters as in TARGET_SCHEMA (sizes in metres). load_target makes one from JSON."""

    type: str
    params: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def from_file(cls, path: PathLike) -> "Target":
        """load_target(path)."""
        return load_target(path)

    def describe(self) -> str:
        """One line: the target as a user would name it."""
        p = self.params
        if self.type == "chessboard":
            c, r = p["inner_corners"]
            return f"chessboard {c}x{r} inner corners, {p['square_m']:g} m squares"
        if self.type == "charuco":
            c, r = p["squares"]
            return (f"ChArUco {c}x{r} squares, {p['square_m']:g} m squares, "
                    f"{p['marker_m']:g} m markers, {p['dictionary']}")
        what = p["dictionary"] if self.type == "aruco" else f"AprilTag {p['family']}"
        which = f" id {p['id']}" if p.get("id") is not None else ""
        return f"{what} marker{which}, {p['size_m']:g} m"

    @property
    def object_points(self) -> Optional[np.ndarray]:
        """The chessboard's inner corners in the target frame (N x 3, metres), in the
        order the detector reports them; None for the other types (they depend on what
        is seen)."""
        if self.type != "chessboard":
            return None
        c, r = self.params["inner_corners"]
        s = self.params["square_m"]
        obj = np.zeros((c * r, 3))
        obj[:, :2] = np.mgrid[0:c, 0:r].T.reshape(-1, 2) * s
        return obj


_APRILTAG_FAMILIES = ("16h5", "25h9", "36h10", "36h11")


def _dictionary_name(v: Any, path: Optional[str]) -> str:
    """A cv2.aruco dictionary constant's name from "DICT_4X4_50", "4x4_50", ..."""
    import cv2

    if not isinstance(v, str) or not v:
        raise _fail(path, f"dictionary {v!r}: expected a name like \"DICT_4X4_50\"")
    name = v.upper()
    if not name.startswith("DICT_"):
        name = "DICT_" + name
    if not hasattr(cv2.aruco, name):
        known = sorted({n for n in dir(cv2.aruco) if n.startswith("DICT_") and n == n.upper()})
        raise _fail(path, f"unknown dictionary {v!r} (known: {', '.join(known)})")
    return name


def _dictionary_size(name: str) -> int:
    """How many markers a cv2.aruco dictionary has (their ids are 0 to size - 1)."""
    import cv2

    return int(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name)).bytesList.shape[0])


def _positive(p: Mapping[str, Any], key: str, path: Optional[str]) -> float:
    v = p[key]
    # _real: an int beyond the doubles (1 and 400 zeros) is no length, not an OverflowError
    f = None if isinstance(v, bool) or not isinstance(v, (int, float)) else _real(v)
    if f is None or f <= 0:
        raise _fail(path, f"{key} {_short(v)}: expected a length in metres > 0")
    return f


def _pair(p: Mapping[str, Any], key: str, least: int, why: str,
          path: Optional[str]) -> Tuple[int, int]:
    """[COLS, ROWS], each from least (why: the reason, for the message) to OpenCV's int
    (beyond it cv2 cannot even parse the pattern size)."""
    v = p[key]
    if (not isinstance(v, (list, tuple)) or len(v) != 2
            or any(isinstance(x, bool) or not isinstance(x, int)
                   or not least <= x <= _MAX_IMAGE_SIDE for x in v)):
        raise _fail(path, f"{key} {_short(v)}: expected [COLS, ROWS], whole numbers from "
                          f"{least} to 2**31 - 1 ({why})")
    return int(v[0]), int(v[1])


def target_from_mapping(d: Any, path: Optional[str] = None) -> Target:
    """A Target from a mapping as in TARGET_SCHEMA (raises InputFileError)."""
    if not isinstance(d, Mapping):
        raise _fail(path, "a target is a JSON object with a \"type\"")
    kind = d.get("type")
    if not isinstance(kind, str) or kind not in TARGET_TYPES:  # a list: unhashable
        raise _fail(path, f"type {_short(kind)}: expected one of {', '.join(TARGET_TYPES)}")
    required, optional = TARGET_TYPES[kind]
    for k in required:
        if k not in d:
            raise _fail(path, f"a {kind} target needs {', '.join(required)}; {k!r} is missing")
    _check_keys(d, ("type",) + required + optional, f"a {kind} target", path)
    p: Dict[str, Any] = {}
    if kind == "chessboard":
        c, r = _pair(d, "inner_corners", 3, "OpenCV's chessboard finders refuse 2 or fewer "
                     "inner corners a side", path)
        p["inner_corners"] = (c, r)
        p["square_m"] = _positive(d, "square_m", path)
        det = d.get("detector", "classic")
        if det not in ("classic", "sb"):
            raise _fail(path, f"detector {det!r}: expected \"classic\" (findChessboardCorners "
                              "and cornerSubPix) or \"sb\" (findChessboardCornersSB)")
        p["detector"] = det
    elif kind == "charuco":
        c, r = _pair(d, "squares", 3, "with 2 squares a side the board's corners are on one "
                     "line, which fixes no pose", path)
        p["squares"] = (c, r)
        p["square_m"] = _positive(d, "square_m", path)
        p["marker_m"] = _positive(d, "marker_m", path)
        if p["marker_m"] >= p["square_m"]:
            raise _fail(path, "marker_m must be smaller than square_m")
        p["dictionary"] = _dictionary_name(d["dictionary"], path)
        # a board has a marker in every other square, ids 0 up; OpenCV builds a board
        # with more than its dictionary holds without a word, and finds it in no image
        need, have = (c * r) // 2, _dictionary_size(p["dictionary"])
        if need > have:
            raise _fail(path, f"a {c}x{r} ChArUco board has {need} markers and "
                              f"{p['dictionary']} only {have}: no such board exists (a "
                              "larger dictionary or fewer squares)")
        legacy = d.get("legacy", False)
        if not isinstance(legacy, bool):
            raise _fail(path, f"legacy {legacy!r}: expected true or false")
        p["legacy"] = legacy
        corners = (c - 1) * (r - 1)
        mc = d.get("min_corners", min(6, corners))
        if isinstance(mc, bool) or not isinstance(mc, int) or not 4 <= mc <= corners:
            raise _fail(path, f"min_corners {_short(mc)}: expected a whole number from 4 to "
                              f"{corners}, the corners of a {c}x{r} board")
        p["min_corners"] = mc
    else:
        if kind == "aruco":
            p["dictionary"] = _dictionary_name(d["dictionary"], path)
        else:
            fam = d["family"]
            f = str(fam).lower()
            f = f[3:] if f.startswith("tag") else f
            if f not in _APRILTAG_FAMILIES:
                raise _fail(path, f"AprilTag family {fam!r}: expected one of "
                                  f"{', '.join(_APRILTAG_FAMILIES)}")
            p["family"] = f
            p["dictionary"] = "DICT_APRILTAG_" + f
        p["size_m"] = _positive(d, "size_m", path)
        mid = d.get("id")
        if mid is not None and (isinstance(mid, bool) or not isinstance(mid, int) or mid < 0):
            raise _fail(path, f"id {mid!r}: expected a marker id, a whole number >= 0")
        have = _dictionary_size(p["dictionary"])
        if mid is not None and mid >= have:  # no image can show it
            raise _fail(path, f"id {mid}: {p['dictionary']} has ids 0 to {have - 1}")
        p["id"] = mid
    return Target(kind, p)


def load_target(source: Union[Target, PathLike, Mapping[str, Any]]) -> Target:
    """A Target from a JSON file, a JSON text (a string beginning with '{'), or a mapping
    (a Target comes back as it is).
    See TARGET_SCHEMA. Raises InputFileError naming the file when it cannot be used."""
    if isinstance(source, Target):
        return source
    if isinstance(source, Mapping):
        return target_from_mapping(source, None)
    s = os.fspath(source)
    if s.lstrip().startswith("{"):
        return target_from_mapping(_json(s, None), None)
    return target_from_mapping(_json(_read_text(s, "target"), s), s)


# ---------------------------------------------------------------------------------------
# The robot log


@documented
@dataclass(frozen=True)
class RobotLine:
    """One ROBOT line: the image's name as written, T_base_gripper (4x4), the pose as
    written to the stream (x y z qx qy qz qw; see parse_robot_line), the
    1-based line number and the 1-based index among the robot's pose lines (every line
    but blank and comment lines: a malformed one counts, so that no line's index
    depends on whether another could be read)."""

    name: str
    T_base_gripper: np.ndarray
    pose: Tuple[float, ...]
    line: int
    index: int


_SEP = re.compile(r"[ \t,]+")
# The decimal numbers of the stream, in ASCII: float() also takes "0_335", Arabic-Indic
# and full-width digits and surrounding white space of every kind, none of which
# build/axxb reads (its strtod does not, either, in a robot log turned into a stream).
# "inf" and "nan" are numbers here, so as to be refused as not finite.
_DECIMAL = re.compile(DECIMAL_SYNTAX + r"|[+-]?(?:inf|infinity|nan)", re.IGNORECASE)


def decimal(tok: str) -> Optional[float]:
    """tok as a float when it is a decimal number (digits, sign, '.', exponent) or an
    infinity or NaN spelt out; None otherwise."""
    return float(tok) if _DECIMAL.fullmatch(tok) else None
# Quaternions this close to unit norm are written as the log has them: build/axxb takes
# them (its default --quat-tol) and normalises them itself.
_WRITE_AS_IS_TOL = 1e-6


def parse_robot_line(text: str, quat_tol: float = 1e-3) -> Optional[Tuple[str, Tuple[float, ...]]]:
    """(name, (x y z qx qy qz qw)) of a robot line, the quaternion normalised unless it
    is within 1e-6 of unit norm already; None for a blank or comment line; ValueError
    with the reason for a bad one (ConfigError, also a ValueError, for a bad quat_tol)."""
    quat_tol = check_quat_tol(quat_tol)  # NaN or -1 would refuse every line, "1e-3" crash
    body = text.split("#", 1)[0] if not text.lstrip().startswith("#") else ""
    fields = [f for f in _SEP.split(body.strip()) if f]
    if not fields:
        return None
    if len(fields) != 8:
        raise ValueError(f"expected 8 fields (an image name, then x y z qx qy qz qw), found "
                         f"{len(fields)}")
    name = fields[0]
    vals = []
    for i, tok in enumerate(fields[1:], 2):
        v = decimal(tok)
        if v is None:
            raise ValueError(f"field {i} is not a number: {tok[:24]!r}")
        if not math.isfinite(v):
            raise ValueError(f"field {i} is not finite: {tok[:24]!r}")
        vals.append(v)
    q = np.array(vals[3:])
    n = float(np.linalg.norm(q))
    if not n > 0.0:  # a tolerance of 1 or more would let it by, to a division by zero
        raise ValueError("quaternion is zero: is the line x y z qx qy qz qw?")
    if not abs(n - 1.0) <= quat_tol:
        raise ValueError(f"quaternion norm {n:.6g} is not 1 (within {quat_tol:g}): is the "
                         "line x y z qx qy qz qw?")
    if abs(n - 1.0) > _WRITE_AS_IS_TOL:  # else as written: the log's own digits
        vals[3:] = [float(x) for x in q / n]
    return name, tuple(vals)


def read_robot(path: PathLike, *, quat_tol: float = 1e-3,
               on_bad_line: Optional[Callable[[int, str], None]] = None) -> List[RobotLine]:
    """The pose lines of a robot log ("image-name x y z qx qy qz qw" a line; fields
    separated by spaces, tabs or commas; '#' starts a comment). A quaternion is normalised
    when its norm is within quat_tol of 1 (robot logs often print 4-6 decimals); a line
    beyond that, with a wrong field count or a field that is not a finite number is bad:
    on_bad_line(line, reason) is called and the line skipped (by default InputFileError
    is raised). Raises InputFileError if the file cannot be read, ConfigError for a
    quat_tol that is not a number >= 0."""
    # checked before the lines: a bad tolerance is the caller's error, not every line's
    quat_tol = check_quat_tol(quat_tol)
    p = os.fspath(path)
    text = _read_text(p, "robot")
    out: List[RobotLine] = []
    index = 0
    for no, raw in enumerate(_lines(text), 1):
        try:
            parsed = parse_robot_line(raw, quat_tol)
            if parsed is None:
                continue
            name, pose = parsed
            # by the C library, from the numbers written to the stream: the pose the CLI
            # reads (its refusals are InvalidInputErrors, ValueErrors: a bad line too)
            T = from_quat(pose[:3], pose[3:])
        except ValueError as e:
            index += 1  # a pose line all the same: the lines after keep their index
            if on_bad_line is None:
                raise _fail(p, str(e), no) from None
            on_bad_line(no, str(e))
            continue
        index += 1
        out.append(RobotLine(name, T, pose, no, index))
    return out
