"""One image to one T_camera_target: find the target's points, then planar PnP.

Points:
- chessboard: findChessboardCorners (adaptive threshold, normalised, fast check) then
  cornerSubPix with a window scaled to the squares as seen; or findChessboardCornersSB
  ("detector": "sb"). The grid is then put in a fixed order (see _orient_chessboard): a
  detector's start corner is arbitrary, and a board whose frame turns by half a turn
  between two images breaks every motion through them.
- ChArUco: cv2.aruco.CharucoDetector (corners interpolated from the markers), then
  cornerSubPix as for a chessboard; the ids fix the frame.
- one ArUco/AprilTag marker: cv2.aruco.ArucoDetector with cornerSubPix refinement of the
  four corners (measured on synthetic tags against the AprilTag and contour refinements:
  the best rotations and 2.5x faster than the AprilTag one; docs/detect.md).

Pose: the target is planar, so solvePnPGeneric(SOLVEPNP_IPPE, or IPPE_SQUARE for one
marker) gives the two poses that a plane seen in perspective admits. Each is refined by
Levenberg-Marquardt (solvePnPRefineLM) on the reprojection error, and the one with the
lower RMS is kept. When both refine to one pose the view is unambiguous; when they stay
two and the other also fits (its RMS under ambiguity_ratio times the best, or under
ambiguity_px), the image does not tell them apart: the pose is flagged ambiguous (a wrong
flip is a gross outlier for AX = XB).

RMS is per point: sqrt(mean |projected - detected|^2) in pixels, as calibrateCamera's.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, List, Mapping, Optional, Tuple, Union

import numpy as np

from ._detect_errors import ImageError
from ._detect_inputs import Camera, Target, load_camera, load_target
from ._errors import ConfigError, InvalidInputError
from ._arrays import real_scalar
from ._tf import from_quat, to_quat
from ._fielddoc import documented

__all__ = ["TargetPose", "AMBIGUITY_RATIO", "AMBIGUITY_PX", "detect_target", "find_points",
           "solve_planar", "read_gray"]

#: Defaults of the ambiguity flag: the other planar solution is a plausible pose when its
#: RMS is under AMBIGUITY_RATIO times the best one's, or under AMBIGUITY_PX pixels. The
#: ratio alone fails for one marker: four corners leave two residual degrees of freedom,
#: so the best RMS is often near 0 and the ratio large by chance. Measured on synthetic
#: AprilTags 18 to 32 px wide (docs/detect.md): every wrong pick had the other solution
#: under 0.45 px, at ratios up to 5.5; with 55 px tags and more, and on the real folders,
#: the other solution fits 0.46 px or worse (the real folders: 6.2 px or worse, or one
#: pose only).
AMBIGUITY_RATIO = 1.5
AMBIGUITY_PX = 0.5

# The charuco half window, as a fraction of the corner-to-marker gap (measured).
GAP_FRACTION = 0.9
# Two refined solutions closer than this are one pose (the two basins of IPPE merged).
_SAME_POSE_RAD = 1e-3


def check_number(name: str, value: Any, least: float, strict: bool = False,
                 also: str = "") -> float:
    """A numeric option as the package checks its keywords (_arrays.real_scalar: a real
    number, numpy scalars included, not a bool or a string), finite (as the command's
    options are), and >= least (> least when strict). ConfigError naming the option
    otherwise (also: the other values accepted, for the message)."""
    expected = f"a finite number {'>' if strict else '>='} {least:g}{also}"
    v = real_scalar(value)
    if not (v is not None and math.isfinite(v) and (v > least if strict else v >= least)):
        raise ConfigError(f"{name}={value!r}: expected {expected}", argument=name)
    return v


def _cv2() -> Any:
    try:
        import cv2
    except ImportError:  # pragma: no cover - the package's test extra has it
        raise ImportError("axxb.detect needs OpenCV: pip install opencv-python-headless") \
            from None
    return cv2


@documented
@dataclass(frozen=True)
class TargetPose:
    """The target's pose in one image.

    T_camera_target  4x4, the pose written to the stream (through its quaternion, so that
                     it is bit for bit what build/axxb reads back)
    rms_px           reprojection RMS of the kept solution, pixels a point
    alt_rms_px       the other planar solution's RMS after refinement, or None when both
                     refine to the same pose (no second minimum)
    ambiguous        alt_rms_px < max(ambiguity_ratio * rms_px, ambiguity_px)
    image_points     N x 2 detected points (pixels, sub-pixel); object_points N x 3 (m)
    pose             (x, y, z, qx, qy, qz, qw): the numbers written to the stream
    """

    T_camera_target: np.ndarray
    rms_px: float
    alt_rms_px: Optional[float]
    ambiguous: bool
    image_points: np.ndarray
    object_points: np.ndarray
    pose: Tuple[float, ...]

    @property
    def n_points(self) -> int:
        return int(self.image_points.shape[0])


def _jpeg_damage(data: bytes) -> Optional[str]:
    """Why a JPEG's segments do not run from its start to an end-of-image marker, or
    None when they do. What follows that marker (padding, a camera's trailer) is not
    looked at; a marker in an embedded thumbnail is inside its APP segment, skipped."""
    n, pos = len(data), 2
    while True:
        if pos >= n:
            return "it ends before its end-of-image marker"
        if data[pos] != 0xFF:
            return f"no marker at byte {pos}"
        while pos < n and data[pos] == 0xFF:  # fill bytes
            pos += 1
        if pos >= n:
            return "it ends before its end-of-image marker"
        code = data[pos]
        pos += 1
        if code == 0xD9:
            return None
        if 0xD0 <= code <= 0xD7 or code == 0x01:  # restarts and TEM: no length
            continue
        length = int.from_bytes(data[pos:pos + 2], "big")
        if pos + 2 > n or length < 2:
            return "it ends before its end-of-image marker" if pos + 2 > n else \
                f"a segment of length {length} at byte {pos}"
        pos += length
        if code == 0xDA:  # a scan: entropy-coded bytes up to the next marker
            while True:
                pos = data.find(b"\xff", pos)
                if pos < 0 or pos + 1 >= n:
                    return "it ends before its end-of-image marker"
                nxt = data[pos + 1]
                if nxt == 0x00 or 0xD0 <= nxt <= 0xD7:  # a stuffed 0xFF, a restart
                    pos += 2
                elif nxt == 0xFF:
                    pos += 1
                else:
                    break


def _png_damage(data: bytes) -> Optional[str]:
    """Why a PNG's chunks do not run to IEND, the critical ones with their CRCs right, or
    None. (libpng takes an ancillary chunk with a wrong CRC: it drops the chunk.)"""
    import zlib

    n, pos = len(data), 8
    while True:
        if pos + 12 > n:
            return "it ends before its IEND chunk"
        length = int.from_bytes(data[pos:pos + 4], "big")
        end = pos + 12 + length
        if end > n:
            return "it ends before its IEND chunk"
        kind = data[pos + 4:pos + 8]
        critical = not kind[0] & 0x20  # the case of the first letter
        if critical and zlib.crc32(data[pos + 4:end - 4]) != int.from_bytes(data[end - 4:end],
                                                                            "big"):
            return f"the CRC of its {kind.decode('latin-1')!r} chunk at byte {pos} is wrong"
        if kind == b"IEND":
            return None
        pos = end


def read_gray(path: Union[str, "os.PathLike[str]"]) -> np.ndarray:
    """An image file as 8-bit grey, a 16-bit or float one scaled from its own range
    (ImageError "unreadable" when OpenCV cannot decode it, or it is a JPEG or PNG cut
    short or damaged; "no_image" when it does not exist)."""
    cv2 = _cv2()
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise ImageError(p, "no_image", "no such image file")
    try:
        with open(p, "rb") as f:
            data = f.read()
    except OSError as e:
        raise ImageError(p, "unreadable", f"cannot read the image ({e.strerror})") from None
    # OpenCV decodes what there is of a JPEG or PNG cut short (a copy interrupted, a
    # full disk) and fills the rest with grey: a board half seen, a wrong pose
    damage = (_jpeg_damage(data) if data[:2] == b"\xff\xd8" else
              _png_damage(data) if data[:8] == b"\x89PNG\r\n\x1a\n" else None)
    if damage is not None:
        raise ImageError(p, "unreadable", f"truncated or corrupt: {damage}")
    # IGNORE_ORIENTATION: the pixels as the sensor laid them out, which the intrinsics
    # describe (imread would turn a JPEG by its EXIF orientation: a portrait shot).
    # ANYDEPTH: a 16-bit image keeps its depth for _as_gray, which scales it by its own
    # range; GRAYSCALE alone shifts it right by 8 bits, and a 12-bit sensor's image
    # (0-4095) came out 0-15, its board lost. Grey from the decoder, as before, and not
    # IMREAD_UNCHANGED and cvtColor: an 8-bit colour JPEG's grey would differ (by up to
    # 15 levels), and with it every stream of colour images.
    flags = cv2.IMREAD_GRAYSCALE | cv2.IMREAD_ANYDEPTH | cv2.IMREAD_IGNORE_ORIENTATION
    img = cv2.imdecode(np.frombuffer(data, np.uint8), flags) if data else None
    if img is None:
        raise ImageError(p, "unreadable", "cannot read the image (not a format OpenCV decodes, "
                                          "or a damaged file)")
    try:
        return _as_gray(img)
    except InvalidInputError as e:  # a float image holding NaN, say: this image's fault
        raise ImageError(p, "unreadable", f"cannot read the image ({e})") from None


def _as_gray(image: Any) -> np.ndarray:
    """image as 8-bit grey; InvalidInputError (argument "image") unless it is a non-empty
    H x W, H x W x 1, 3 (BGR) or 4 (BGRA) array of finite real numbers (OpenCV's own
    assertion otherwise, or a complex image cast with a warning)."""
    cv2 = _cv2()
    try:
        a = np.asarray(image)
    except (ValueError, TypeError) as e:  # ragged nested sequences
        raise InvalidInputError(f"image: not an array of numbers ({e})",
                                argument="image") from None
    if a.dtype.kind not in "buif":
        raise InvalidInputError(f"image: expected an array of real numbers, got dtype "
                                f"{a.dtype}", argument="image")
    if a.size == 0:
        raise InvalidInputError(f"image: empty ({'x'.join(map(str, a.shape))})",
                                argument="image")
    if a.dtype.kind == "f":
        bad = ~np.isfinite(a)
        if bad.any():  # the range it is scaled by would be NaN: every pixel garbage
            where = np.argwhere(bad)[0]
            raise InvalidInputError(f"image: NaN or infinite values ({int(bad.sum())} of "
                                    f"them, the first at {tuple(int(i) for i in where)})",
                                    argument="image")
    if a.dtype.kind == "b":
        a = a.astype(np.uint8) * 255
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.ndim == 3 and a.shape[2] in (3, 4):
        if a.dtype not in (np.uint8, np.uint16, np.float32):  # what cvtColor takes
            a = a.astype(np.float32)
        a = cv2.cvtColor(a, cv2.COLOR_BGR2GRAY if a.shape[2] == 3 else cv2.COLOR_BGRA2GRAY)
    if a.ndim != 2:
        raise InvalidInputError(f"image: an image is H x W (grey), H x W x 3 (BGR) or "
                                f"H x W x 4 (BGRA), not {a.shape}", argument="image")
    if a.dtype != np.uint8:  # 16-bit and float images: scaled to their own range
        f = a.astype(np.float64)
        lo, hi = float(f.min()), float(f.max())
        a = np.zeros(a.shape, np.uint8) if hi <= lo else \
            np.round((f - lo) * (255.0 / (hi - lo))).astype(np.uint8)
    return np.ascontiguousarray(a)


def _criteria() -> Tuple[int, int, float]:
    cv2 = _cv2()
    return (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-4)


def _subpix(gray: np.ndarray, pts: np.ndarray, reach_px: float) -> np.ndarray:
    """cornerSubPix with a half window of reach_px (clipped to 2..15): what the caller
    knows to be clear of other edges around each corner."""
    cv2 = _cv2()
    w = int(min(15, max(2, round(reach_px))))
    p = np.ascontiguousarray(pts.reshape(-1, 1, 2), dtype=np.float32)
    cv2.cornerSubPix(gray, p, (w, w), (-1, -1), _criteria())
    return p.reshape(-1, 2).astype(np.float64)


def _grid_spacing(pts: np.ndarray, cols: int, rows: int) -> float:
    g = pts.reshape(rows, cols, 2)
    dx = np.linalg.norm(np.diff(g, axis=1), axis=2)
    dy = np.linalg.norm(np.diff(g, axis=0), axis=2)
    return float(min(dx.min(), dy.min()))


def _orient_chessboard(gray: np.ndarray, pts: np.ndarray, cols: int, rows: int) -> np.ndarray:
    """The corners in the order of the frame of TARGET_SCHEMA: x along a row, y along a
    column, z into the board (so the grid turns clockwise in the image, whose y is down),
    and, when cols + rows is odd, the square between the first four corners dark."""
    cv2 = _cv2()
    g: np.ndarray = pts.reshape(rows, cols, 2).copy()  # (rows, cols, 2); [::-1] keeps it
    # handedness: the signed area of every cell, so one bad corner cannot flip it
    ex = g[:-1, 1:] - g[:-1, :-1]
    ey = g[1:, :-1] - g[:-1, :-1]
    if float(np.sum(ex[..., 0] * ey[..., 1] - ex[..., 1] * ey[..., 0])) < 0:
        g = g[::-1]  # rows reversed: a mirror of the grid, made a rotation again
    if (cols + rows) % 2 == 1:
        centres = (g[:-1, :-1] + g[:-1, 1:] + g[1:, :-1] + g[1:, 1:]) / 4.0
        size = max(1, int(0.15 * _grid_spacing(g.reshape(-1, 2), cols, rows)))
        img = gray.astype(np.float32)
        vals = np.array([[float(cv2.getRectSubPix(img, (2 * size + 1, 2 * size + 1),
                                                  (float(c[0]), float(c[1]))).mean())
                          for c in row] for row in centres])
        parity = np.add.outer(np.arange(rows - 1), np.arange(cols - 1)) % 2
        even, odd = vals[parity == 0].mean(), vals[parity == 1].mean()
        if even > odd:  # the first square is light: the half turn starts at the dark one
            g = g[::-1, ::-1]
    return g.reshape(-1, 2)


def _chessboard(gray: np.ndarray, t: Target) -> Tuple[np.ndarray, np.ndarray]:
    cv2 = _cv2()
    cols, rows = t.params["inner_corners"]
    if t.params["detector"] == "sb":
        flags = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY
        ok, c = cv2.findChessboardCornersSB(gray, (cols, rows), flags=flags)
        if not ok:
            raise _not_found(t)
        pts = c.reshape(-1, 2).astype(np.float64)
    else:
        flags = (cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
                 | cv2.CALIB_CB_FAST_CHECK)
        ok, c = cv2.findChessboardCorners(gray, (cols, rows), flags=flags)
        if not ok:
            raise _not_found(t)
        pts = c.reshape(-1, 2).astype(np.float64)
        # 0.4 of the corner spacing keeps clear of the neighbouring corners under strong
        # perspective (measured: 0.25, 0.4 and 0.6 are equally accurate on the synthetic
        # boards, OpenCV's fixed 11 px reaches the next corner on small boards)
        pts = _subpix(gray, pts, 0.4 * _grid_spacing(pts, cols, rows))
    pts = _orient_chessboard(gray, pts, cols, rows)
    obj = t.object_points
    assert obj is not None
    return pts, obj


def _dictionary(name: str) -> Any:
    cv2 = _cv2()
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


def _charuco(gray: np.ndarray, t: Target) -> Tuple[np.ndarray, np.ndarray]:
    cv2 = _cv2()
    p = t.params
    board = cv2.aruco.CharucoBoard(tuple(p["squares"]), p["square_m"], p["marker_m"],
                                   _dictionary(p["dictionary"]))
    board.setLegacyPattern(bool(p["legacy"]))
    det = cv2.aruco.CharucoDetector(board)
    ch_corners, ch_ids, m_corners, m_ids = det.detectBoard(gray)
    n = 0 if ch_ids is None else len(ch_ids)
    if n < p["min_corners"]:
        seen = 0 if m_ids is None else len(m_ids)
        raise ImageError("", "not_found",
                         f"target not found ({t.describe()}: {n} corners from {seen} markers, "
                         f"{p['min_corners']} needed)")
    ids = ch_ids.ravel()
    obj = np.asarray(board.getChessboardCorners(), dtype=np.float64)[ids]
    pts = ch_corners.reshape(-1, 2).astype(np.float64)
    # corners on one line (a single row or column seen) fix no pose
    centred = obj[:, :2] - obj[:, :2].mean(axis=0)
    sv = np.linalg.svd(centred, compute_uv=False)
    if sv[1] < 1e-6 * max(sv[0], 1e-12):
        raise ImageError("", "not_found", f"target not found ({t.describe()}: the {n} corners "
                                          "seen are on one line)")
    # CharucoDetector's corners are interpolated from the markers' homographies: biased by
    # up to a few tenths of a pixel (measured: 0.5 mm at 0.5 m). cornerSubPix corrects
    # them if its window keeps clear of the markers, which begin (square - marker) / 2
    # from each corner along both axes.
    gap_px = _px_per_m(pts, obj) * (p["square_m"] - p["marker_m"]) / 2.0
    pts = _subpix(gray, pts, GAP_FRACTION * gap_px)
    return pts, obj


def _px_per_m(pts: np.ndarray, obj: np.ndarray) -> float:
    """The smallest image scale of the board, pixels a metre, from its point pairs."""
    d_img = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
    d_obj = np.linalg.norm(obj[:, None, :2] - obj[None, :, :2], axis=2)
    mask = d_obj > 0
    return float(np.min(d_img[mask] / d_obj[mask])) if mask.any() else 0.0


def _marker(gray: np.ndarray, t: Target) -> Tuple[np.ndarray, np.ndarray]:
    cv2 = _cv2()
    p = t.params
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    det = cv2.aruco.ArucoDetector(_dictionary(p["dictionary"]), params)
    corners, ids, _rejected = det.detectMarkers(gray)
    seen = [] if ids is None else [int(i) for i in ids.ravel()]
    want = p.get("id")
    if want is None:
        if len(seen) != 1:
            if not seen:
                raise _not_found(t)
            raise ImageError("", "not_found", f"target not found: {len(seen)} markers seen "
                                              f"(ids {', '.join(map(str, sorted(seen)))}); give "
                                              "the target's \"id\"")
        k = 0
    else:
        hits = [i for i, s in enumerate(seen) if s == want]
        if len(hits) != 1:
            what = "not seen" if not hits else f"seen {len(hits)} times"
            others = f" (ids seen: {', '.join(map(str, sorted(seen)))})" if seen else ""
            raise ImageError("", "not_found", f"target not found ({t.describe()}: id {want} "
                                              f"{what}{others})")
        k = hits[0]
    h = p["size_m"] / 2.0
    # IPPE_SQUARE's order, the marker's own corner order (top-left, clockwise)
    obj = np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])
    return corners[k].reshape(4, 2).astype(np.float64), obj


def _not_found(t: Target) -> ImageError:
    return ImageError("", "not_found", f"target not found ({t.describe()})")


def find_points(image: Any, target: Target) -> Tuple[np.ndarray, np.ndarray]:
    """The target's points in an image: (image points N x 2 in pixels, object points
    N x 3 in metres in the target frame). Raises ImageError "not_found"."""
    gray = _as_gray(image)
    if target.type == "chessboard":
        return _chessboard(gray, target)
    if target.type == "charuco":
        return _charuco(gray, target)
    return _marker(gray, target)


# Skew. OpenCV's camera model has none: solvePnP, solvePnPRefineLM and projectPoints read
# fx, fy, cx, cy and ignore K[0, 1], so a skewed camera handed to them gives the pose of
# an unskewed one. K = [[fx s cx] [0 fy cy] [0 0 1]] is the unskewed K0 followed by a
# shear of the pixels: u = u0 + (s / fy) (v0 - cy), v = v0 (u0, v0 the pixels K0 makes
# of the same distorted normalised point). So the detected points are unsheared, solved
# with K0 and the distortion as OpenCV models them, and the solution's projections
# sheared back to measure the RMS in the image's own pixels. The refinement minimises
# the residuals in unsheared pixels, which differ from the image's by the shear
# [[1 s/fy] [0 1]] (a few percent for any real skew): a second-order change of the
# weighting, not of the model. A camera without skew takes none of these steps, and
# its poses are what they were, bit for bit.


def _shear(camera: Camera) -> float:
    return float(camera.K[0, 1] / camera.K[1, 1])


def _unskewed(camera: Camera) -> np.ndarray:
    K0 = camera.K.copy()
    K0[0, 1] = 0.0
    return K0


def _skew_points(pts: np.ndarray, camera: Camera, sign: float) -> np.ndarray:
    """Pixels of K0 -> pixels of K (sign 1), or back (sign -1); N x 2."""
    out = np.array(pts, dtype=np.float64).reshape(-1, 2)
    out[:, 0] += sign * _shear(camera) * (out[:, 1] - camera.K[1, 2])
    return out


def _rms(obj: np.ndarray, pts: np.ndarray, rvec: np.ndarray, tvec: np.ndarray,
         camera: Camera) -> float:
    """Reprojection RMS in the image's pixels (pts are the detected points)."""
    cv2 = _cv2()
    if camera.K[0, 1] == 0:
        proj, _ = cv2.projectPoints(obj, rvec, tvec, camera.K, camera.dist)
        proj = proj.reshape(-1, 2)
    else:
        proj, _ = cv2.projectPoints(obj, rvec, tvec, _unskewed(camera), camera.dist)
        proj = _skew_points(proj, camera, 1.0)
    return float(np.sqrt(np.mean(np.sum((proj - pts) ** 2, axis=1))))


def solve_planar(image_points: np.ndarray, object_points: np.ndarray, camera: Camera, *,
                 square: bool = False) -> List[Tuple[float, np.ndarray, np.ndarray]]:
    """The planar PnP solutions, refined, best first: [(rms_px, rvec, tvec), ...], one or
    two of them (two refined solutions within 1e-3 rad of each other count as one).
    square: the four corners of one marker in IPPE_SQUARE's order. The camera's skew is
    applied (see above); rms_px is in the image's pixels."""
    cv2 = _cv2()
    obj = np.ascontiguousarray(object_points, dtype=np.float64).reshape(-1, 1, 3)
    pts = np.ascontiguousarray(image_points, dtype=np.float64).reshape(-1, 1, 2)
    p2 = pts.reshape(-1, 2)
    K = camera.K
    if camera.K[0, 1] != 0:  # what OpenCV's model can take: unsheared points, K0
        K = _unskewed(camera)
        pts = np.ascontiguousarray(_skew_points(p2, camera, -1.0).reshape(-1, 1, 2))
    flag = cv2.SOLVEPNP_IPPE_SQUARE if square else cv2.SOLVEPNP_IPPE
    try:
        n, rvecs, tvecs, _errs = cv2.solvePnPGeneric(obj, pts, K, camera.dist, flags=flag)
    except cv2.error:
        return []
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 200, 1e-12)
    sols: List[Tuple[float, np.ndarray, np.ndarray]] = []
    for rv, tv in zip(rvecs[:n], tvecs[:n]):
        rv = np.array(rv, dtype=np.float64).reshape(3, 1)
        tv = np.array(tv, dtype=np.float64).reshape(3, 1)
        rv, tv = cv2.solvePnPRefineLM(obj, pts, K, camera.dist, rv, tv, crit)
        if not (np.isfinite(rv).all() and np.isfinite(tv).all()) or tv[2, 0] <= 0:
            continue
        sols.append((_rms(obj, p2, rv, tv, camera), rv.ravel().copy(), tv.ravel().copy()))
    sols.sort(key=lambda s: s[0])
    if len(sols) == 2:
        Ra = cv2.Rodrigues(sols[0][1])[0]
        Rb = cv2.Rodrigues(sols[1][1])[0]
        c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
        if math.acos(max(-1.0, min(1.0, c))) < _SAME_POSE_RAD:
            sols = sols[:1]
    return sols


PathOrMapping = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def detect_target(image: Any, camera: Union[Camera, PathOrMapping],
                  target: Union[Target, PathOrMapping], *,
                  ambiguity_ratio: float = AMBIGUITY_RATIO,
                  ambiguity_px: float = AMBIGUITY_PX,
                  max_rms_px: Optional[float] = None) -> TargetPose:
    """T_camera_target of the target in one image (an ndarray, grey or BGR, or a path).
    camera and target as detect_poses takes them: a Camera or Target, a file, or a
    mapping (load_camera, load_target; a target also as JSON text).

    Raises ImageError: "no_image"/"unreadable" (a path that gives no image),
    "size_mismatch" (the camera's width x height is known and differs), "not_found",
    and "over_threshold" when max_rms_px is given and the RMS is over it; ConfigError
    for an option out of its range; InvalidInputError for an array that is no image
    (empty, complex, of another shape)."""
    cv2 = _cv2()
    camera = load_camera(camera)  # a Camera or a Target comes back as it is
    target = load_target(target)
    ambiguity_ratio = check_number("ambiguity_ratio", ambiguity_ratio, 1.0)
    ambiguity_px = check_number("ambiguity_px", ambiguity_px, 0.0)
    if max_rms_px is not None:
        max_rms_px = check_number("max_rms_px", max_rms_px, 0.0, strict=True, also=", or None")
    name = ""
    if isinstance(image, (str, os.PathLike)):
        name = os.fspath(image)
        image = read_gray(name)
    gray = _as_gray(image)
    h, w = gray.shape
    if camera.width is not None and camera.height is not None and \
            (w, h) != (camera.width, camera.height):
        raise ImageError(name, "size_mismatch", f"image is {w}x{h}, the camera's intrinsics "
                                                f"are for {camera.width}x{camera.height}")
    try:
        pts, obj = find_points(gray, target)
    except ImageError as e:
        raise ImageError(name, e.kind, e.reason) from None
    sols = solve_planar(pts, obj, camera, square=target.type in ("aruco", "apriltag"))
    if not sols:
        raise ImageError(name, "not_found", "target found but no pose fits its points")
    rms, rv, tv = sols[0]
    alt = sols[1][0] if len(sols) > 1 else None
    if max_rms_px is not None and not rms <= max_rms_px:
        raise ImageError(name, "over_threshold", f"reprojection RMS {rms:.3f} px is over the "
                                                 f"limit of {max_rms_px:g} px")
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(rv)[0]
    T[:3, 3] = tv
    t, q = to_quat(T)
    T = from_quat(t, q)
    ambiguous = alt is not None and alt < max(ambiguity_ratio * rms, ambiguity_px)
    pts.flags.writeable = False
    T.flags.writeable = False
    pose = tuple(float(v) for v in t) + tuple(float(v) for v in q)
    return TargetPose(T, rms, alt, ambiguous, pts, np.asarray(obj, dtype=np.float64), pose)
