"""axxb.detect: from images of a calibration target to the pose stream of build/axxb.

The command `axxb-detect --camera CAMERA --target TARGET --robot ROBOT [IMAGE|DIR]...`
and the functions below do the same thing: for each line "image-name x y z qx qy qz qw"
of ROBOT (the robot's T_base_gripper when the image was taken), find the target in the
image, solve its pose T_camera_target, and write the sample line

    t  x y z qx qy qz qw  x y z qx qy qz qw  # image=NAME rms_px=R alt_rms_px=A points=N
       T_base_gripper     T_camera_target

of DESIGN.md section 5 (its default layout), in ROBOT's order. t is the last number in
the image's file name (image-12.png -> 12), so that no line depends on which other lines
were skipped; for names without digits, or with time="index", it is the robot line's
index among ROBOT's pose lines (all but blank and comment lines, a malformed line
counted, for the same reason).

Notebook use:

    import axxb
    dets = axxb.detect_poses("robot.txt", camera="camera.json", target="target.json")
    est = dets.calibrate(mount="eye-in-hand")   # = axxb-detect ... | axxb, bit for bit
    dets.write("poses.txt")                    # the stream axxb-detect prints

Entry points: detect_poses, iter_detections (the same, one event at a time),
detect_target (one image), load_camera, load_target, read_robot, write_stream, main (the
command). Inputs: see axxb._detect_inputs (formats) and TARGET_SCHEMA; method: see
axxb._detect_pose. Errors derive from axxb.Error: DetectError, InputFileError,
ImageError; skipped images are DetectWarning warnings by default.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import sys
import time as _time
from dataclasses import dataclass
from typing import (IO, Any, Callable, Dict, Iterable, Iterator, List, Mapping, Optional,
                    Sequence, Tuple, Union)

import numpy as np

from ._core import Estimate
from ._detect_errors import (PROG, SKIP_KINDS, DetectError, DetectWarning, ImageError,
                             InputFileError)
from ._detect_inputs import (TARGET_SCHEMA, TARGET_TYPES, Camera, RobotLine, Target,
                             decimal, load_camera, load_target, read_robot)
from ._detect_pose import (AMBIGUITY_PX, AMBIGUITY_RATIO, TargetPose, check_number,
                           detect_target, find_points, read_gray)
from ._errors import ConfigError, warn_at_caller
from ._tf import check_quat_tol
from ._fielddoc import documented

__all__ = [
    "Camera", "Target", "RobotLine", "TargetPose", "Detection", "Skipped", "Detections",
    "detect_poses", "iter_detections", "detect_target", "find_points", "load_camera",
    "load_target", "read_robot", "read_gray", "write_stream", "stream_header", "main",
    "DetectError", "InputFileError", "ImageError", "DetectWarning",
    "TARGET_SCHEMA", "TARGET_TYPES", "SKIP_KINDS", "AMBIGUITY_RATIO", "AMBIGUITY_PX",
    "DEFAULT_MAX_RMS_PX",
    "IMAGE_EXTENSIONS",
]

#: Default reprojection RMS over which an image is rejected, pixels. The real folders'
#: images come at 0.08 to 0.93 px (docs/detect.md): 2 px leaves room for softer
#: lenses and rejects a mis-detection or a wrong intrinsics file.
DEFAULT_MAX_RMS_PX = 2.0
#: Files taken from a folder given on the command line (case does not matter).
IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm",
                    ".pnm", ".webp", ".jp2")

PathLike = Union[str, "os.PathLike[str]"]


@documented
@dataclass(frozen=True)
class Detection:
    """One sample of the stream: the robot line and the pose found in its image."""

    name: str                   # the image's name as ROBOT writes it
    path: str                   # the image file read
    t: float                    # the stream's time stamp (see the module docstring)
    robot_line: int             # 1-based line in ROBOT
    T_base_gripper: np.ndarray  # 4x4, as build/axxb reads it from the line
    T_camera_target: np.ndarray  # 4x4, likewise
    robot_pose: Tuple[float, ...]   # x y z qx qy qz qw written for T_base_gripper
    camera_pose: Tuple[float, ...]  # x y z qx qy qz qw written for T_camera_target
    rms_px: float
    alt_rms_px: Optional[float]
    ambiguous: bool
    n_points: int

    def line(self) -> str:
        """The stream line (no line end)."""
        nums = " ".join([_time_text(self.t)] + [_num(v) for v in self.robot_pose
                                                 + self.camera_pose])
        alt = "none" if self.alt_rms_px is None else f"{self.alt_rms_px:.3f}"
        flag = " ambiguous" if self.ambiguous else ""
        return (f"{nums}  # image={self.name} rms_px={self.rms_px:.3f} alt_rms_px={alt} "
                f"points={self.n_points}{flag}")


@documented
@dataclass(frozen=True)
class Skipped:
    """An image or robot line that gave no sample: name (the image, or "ROBOT:LINE"),
    kind (one of SKIP_KINDS), reason, robot_line (the ROBOT line concerned, None for an
    image that no line names) and message (the command's stderr line)."""

    name: str
    kind: str
    reason: str
    robot_line: Optional[int] = None

    @property
    def message(self) -> str:
        return f"{PROG}: {self.name}: {self.reason}"


class Detections(List[Detection]):
    """The samples of detect_poses, in ROBOT's order (a list of Detection), with what was
    skipped (.skipped, a list of Skipped) and the arrays for axxb.calibrate."""

    def __init__(self, items: Iterable[Detection] = (), skipped: Iterable[Skipped] = (),
                 header: Sequence[str] = (), mount: Optional[str] = None) -> None:
        super().__init__(items)
        self.skipped: List[Skipped] = list(skipped)
        self.header: List[str] = list(header)
        #: the mount given to detect_poses (the stream's '# mount:' header), or None
        self.mount = mount

    @property
    def T_base_gripper(self) -> np.ndarray:
        """(N, 4, 4)."""
        return np.array([d.T_base_gripper for d in self]).reshape(-1, 4, 4)

    @property
    def T_camera_target(self) -> np.ndarray:
        """(N, 4, 4)."""
        return np.array([d.T_camera_target for d in self]).reshape(-1, 4, 4)

    @property
    def t(self) -> np.ndarray:
        return np.array([d.t for d in self], dtype=np.float64)

    def lines(self) -> List[str]:
        """The stream's lines, header first (no line ends)."""
        return self.header + [d.line() for d in self]

    def write(self, file: Union[PathLike, IO[str]]) -> None:
        """Write the stream (the command's standard output) to a path or a text file."""
        write_stream(self, file)

    def calibrate(self, **config: Any) -> Estimate:
        """axxb.calibrate on these samples (config: mount, mode, ...): the estimate that
        build/axxb makes of the written stream. The mount defaults to the one given to
        detect_poses, as build/axxb takes it from the stream's header; batch_refine
        to False, build/axxb's online estimate (True refines it over all samples, from
        50 of them: axxb.calibrate)."""
        from ._core import calibrate

        if self.mount is not None:
            config.setdefault("mount", self.mount)
        config.setdefault("batch_refine", False)
        return calibrate(self.T_base_gripper, self.T_camera_target, t=self.t, **config)


def _num(v: float) -> str:
    # repr is the shortest text that reads back to the same double (strtod in the CLI)
    return repr(float(v))


def _time_text(t: float) -> str:
    return str(int(t)) if t.is_integer() and abs(t) < 2.0 ** 53 else repr(t)


_LAST_NUMBER = re.compile(r"(\d+)(?!.*\d)")


def _time_of(r: RobotLine, how: str) -> float:
    if how == "name":
        stem = os.path.splitext(os.path.basename(r.name))[0]
        m = _LAST_NUMBER.search(stem)
        if m:
            return float(int(m.group(1)))
    return float(r.index)


def stream_header(camera: Camera, target: Target, mount: Optional[str] = None) -> List[str]:
    """The comment lines that begin the stream (and its '# mount:' line when mount is
    given, which build/axxb's --mount auto takes)."""
    K = camera.K
    skew = f" skew {K[0, 1]:.6g}" if K[0, 1] != 0 else ""  # said only when there is one
    lines = [
        f"# {PROG}: t  T_base_gripper (x y z qx qy qz qw)  T_camera_target "
        "(x y z qx qy qz qw); metres",
        f"# camera {camera.source}: fx {K[0, 0]:.6g} fy {K[1, 1]:.6g} cx {K[0, 2]:.6g} "
        f"cy {K[1, 2]:.6g}{skew}, {camera.dist.size} distortion terms; target: "
        f"{target.describe()}",
    ]
    if mount is not None:
        lines.append(f"# mount: {mount}")
    return lines


def _is_image_file(p: str) -> bool:
    return os.path.splitext(p)[1].lower() in IMAGE_EXTENSIONS


def _images_in(folder: str) -> List[str]:
    """The image files of a folder ("" the current one), sorted, as joined to it."""
    return sorted(os.path.join(folder, f) for f in os.listdir(folder or os.curdir)
                  if _is_image_file(f) and os.path.isfile(os.path.join(folder, f)))


def _expand(images: Union[PathLike, Iterable[PathLike]]) -> List[str]:
    """The image files of IMAGE arguments (files or folders), each path once: a folder
    and one of its files, or overlapping globs, name some paths twice, and a second copy
    would be matched by no robot line and reported as unnamed although it was used. The
    first occurrence is kept, so the order is the arguments'. Another name of the same
    file (a symbolic link) stays: a robot line may name either, and the
    other name is then neither read nor reported (iter_detections)."""
    if isinstance(images, (str, os.PathLike)):
        images = [images]  # one file or folder, not a sequence of one-letter names
    out: List[str] = []
    seen = set()
    for im in images:
        p = os.fspath(im)
        found = _images_in(p) if os.path.isdir(p) else [p]
        for f in found:
            key = os.path.normcase(os.path.abspath(f))
            if key not in seen:
                seen.add(key)
                out.append(f)
    return out


def _real(path: str) -> str:
    """The file a path names, symbolic links followed, as _expand compares paths."""
    return os.path.normcase(os.path.realpath(path))


class _Matcher:
    """Robot names -> given image files: by path (relative to ROBOT's folder or as
    given), else by file name when one given image has it."""

    def __init__(self, images: List[str], robot_dir: str) -> None:
        self.images = images
        self.robot_dir = robot_dir
        self.by_path: Dict[str, int] = {}
        self.by_base: Dict[str, List[int]] = {}
        for i, p in enumerate(images):
            self.by_path.setdefault(os.path.normcase(os.path.abspath(p)), i)
            self.by_base.setdefault(os.path.basename(p), []).append(i)

    def find(self, name: str) -> Optional[int]:
        for cand in (os.path.join(self.robot_dir, name), name):
            i = self.by_path.get(os.path.normcase(os.path.abspath(cand)))
            if i is not None:
                return i
        hits = self.by_base.get(os.path.basename(name), [])
        return hits[0] if len(hits) == 1 else None

    def namesakes(self, name: str) -> List[str]:
        """The given images that name, found by no path, could be: two or more of the
        same file name (none when find finds one)."""
        if self.find(name) is not None:
            return []
        hits = self.by_base.get(os.path.basename(name), [])
        return [self.images[i] for i in hits] if len(hits) > 1 else []


Event = Union[Detection, Skipped]


def _check_options(max_rms_px: Any, ambiguity_ratio: Any, ambiguity_px: Any,
                   reject_ambiguous: Any, time_from: Any, quat_tol: Any) -> None:
    """The keywords of detect_poses, by the package's own checks (a numpy scalar is a
    number, a bool is not, NaN is out of every range), before any file is read."""
    if max_rms_px is not None:
        check_number("max_rms_px", max_rms_px, 0.0, strict=True, also=", or None")
    check_number("ambiguity_ratio", ambiguity_ratio, 1.0)
    check_number("ambiguity_px", ambiguity_px, 0.0)
    check_quat_tol(quat_tol)
    if not isinstance(reject_ambiguous, (bool, np.bool_)):  # as Calibrator's refine
        raise ConfigError(f"reject_ambiguous={reject_ambiguous!r}: expected True or False",
                          argument="reject_ambiguous")
    if not isinstance(time_from, str) or time_from not in ("name", "index"):
        raise ConfigError(f"time={time_from!r}: expected 'name' or 'index'", argument="time")


def iter_detections(robot: PathLike, camera: Union[Camera, PathLike, Mapping[str, Any]],
                    target: Union[Target, PathLike, Mapping[str, Any]],
                    images: Union[None, PathLike, Iterable[PathLike]] = None, *,
                    max_rms_px: Optional[float] = DEFAULT_MAX_RMS_PX,
                    ambiguity_ratio: float = AMBIGUITY_RATIO,
                    ambiguity_px: float = AMBIGUITY_PX, reject_ambiguous: bool = False,
                    time: str = "name", quat_tol: float = 1e-3) -> Iterator[Event]:
    """The events of detect_poses as they happen: a Detection for each sample, a Skipped
    for each image or robot line that gives none. Images that no robot line names (of
    those given, or without images given, in the folders of those the lines name) come
    first, then ROBOT's bad lines, then ROBOT's lines in order."""
    _check_options(max_rms_px, ambiguity_ratio, ambiguity_px, reject_ambiguous, time,
                   quat_tol)
    cam = load_camera(camera)
    tgt = load_target(target)
    rpath = os.fspath(robot)
    bad: List[Skipped] = []
    lines = read_robot(rpath, quat_tol=quat_tol,
                       on_bad_line=lambda no, why: bad.append(
                           Skipped(f"{rpath}:{no}", "bad_robot_line", f"{why}; line skipped",
                                   no)))
    robot_dir = os.path.dirname(rpath)
    matcher: Optional[_Matcher] = None
    if images is not None:
        matcher = _Matcher(_expand(images), robot_dir)
        wanted = {matcher.find(r.name) for r in lines}
        used = {_real(matcher.images[i]) for i in wanted if i is not None}
        # an image that a line names by a file name that others have too
        vague: Dict[str, int] = {}
        for r in lines:
            for p in matcher.namesakes(r.name):
                vague.setdefault(p, r.line)
        for i, p in enumerate(matcher.images):
            # another name of a file a robot line uses (a link and its target given):
            # read once, under the name the line gives, and not reported
            if i in wanted or _real(p) in used:
                continue
            if p in vague:
                yield Skipped(p, "no_robot_line", f"{rpath}:{vague[p]} names it by its file "
                                                  "name only, which other images given have "
                                                  "too; skipped")
            elif os.path.exists(p):
                yield _unnamed(p, rpath)
            else:
                yield Skipped(p, "no_image", "no such file or folder; skipped")
    else:
        # the folders of the lines' images (ROBOT's, most often): an image there that no
        # line names, one shot too many or a line lost, is said as a given one would be
        paths = [_image_path(r, robot_dir) for r in lines]
        used = {_real(p) for p in paths}
        for folder in dict.fromkeys(os.path.dirname(p) for p in paths):
            if os.path.isdir(folder or os.curdir):
                yield from (_unnamed(p, rpath) for p in _images_in(folder)
                            if _real(p) not in used)
    yield from bad
    first: Dict[str, int] = {}
    for r in lines:
        where = f"{rpath}:{r.line}"
        if matcher is not None:
            found = matcher.find(r.name)
            same = matcher.namesakes(r.name)
            if same:
                yield Skipped(where, "no_image", f"{r.name}: {len(same)} of the images given "
                                                 f"have this file name ({', '.join(same)}): "
                                                 "name it by its path; line skipped", r.line)
                continue
            if found is None:
                yield Skipped(where, "no_image", f"{r.name}: not among the images given; "
                                                 "line skipped", r.line)
                continue
            path = matcher.images[found]
        else:
            path = _image_path(r, robot_dir)
        key = os.path.normcase(os.path.abspath(path))
        if key in first:
            yield Skipped(where, "duplicate", f"{r.name}: named again (first on line "
                                              f"{first[key]}); line skipped", r.line)
            continue
        first[key] = r.line
        if not os.path.isfile(path):
            yield Skipped(where, "no_image", f"{r.name}: no such image file ({path}); "
                                             "line skipped", r.line)
            continue
        try:
            pose = detect_target(path, cam, tgt, ambiguity_ratio=ambiguity_ratio,
                                 ambiguity_px=ambiguity_px, max_rms_px=max_rms_px)
        except ImageError as e:
            yield Skipped(path, e.kind, e.reason + "; skipped", r.line)
            continue
        if pose.ambiguous and reject_ambiguous:
            yield Skipped(path, "ambiguous", _ambiguity(pose) + "; skipped", r.line)
            continue
        yield Detection(r.name, path, _time_of(r, time), r.line, r.T_base_gripper,
                        pose.T_camera_target, r.pose, pose.pose, pose.rms_px,
                        pose.alt_rms_px, pose.ambiguous, pose.n_points)


def _image_path(r: RobotLine, robot_dir: str) -> str:
    """The image a robot line names, when no images are given: in ROBOT's folder."""
    return r.name if os.path.isabs(r.name) else os.path.join(robot_dir, r.name)


def _unnamed(path: str, rpath: str) -> Skipped:
    return Skipped(path, "no_robot_line", f"no line of {rpath} names this image; skipped")


def _ambiguity(p: Any) -> str:
    return (f"ambiguous pose: the other planar solution fits with {p.alt_rms_px:.3f} px "
            f"against {p.rms_px:.3f} px")


def _kept_ambiguous(d: Detection) -> DetectWarning:
    """The note of an ambiguous pose written; str() is the command's stderr line."""
    return DetectWarning(d.path, "ambiguous", f"{_ambiguity(d)}; kept (flagged in its comment)")


OnSkip = Union[str, Callable[[Skipped], Any]]


def _skip_handler(on_skip: OnSkip) -> Callable[[Skipped], None]:
    if callable(on_skip):
        return on_skip
    if on_skip == "warn":
        return lambda s: warn_at_caller(DetectWarning(s.name, s.kind, s.reason))
    if on_skip == "skip":
        return lambda s: None
    if on_skip == "raise":
        def fail(s: Skipped) -> None:
            raise ImageError(s.name, s.kind, s.reason)
        return fail
    raise ConfigError(f"on_skip={on_skip!r}: expected 'warn', 'skip', 'raise' or a callable",
                      argument="on_skip")


def detect_poses(robot: PathLike, camera: Union[Camera, PathLike, Mapping[str, Any]],
                 target: Union[Target, PathLike, Mapping[str, Any]],
                 images: Union[None, PathLike, Iterable[PathLike]] = None, *,
                 max_rms_px: Optional[float] = DEFAULT_MAX_RMS_PX,
                 ambiguity_ratio: float = AMBIGUITY_RATIO, ambiguity_px: float = AMBIGUITY_PX,
                 reject_ambiguous: bool = False, time: str = "name", quat_tol: float = 1e-3,
                 mount: Optional[str] = None,
                 on_skip: OnSkip = "warn") -> Detections:
    """The samples of a folder of target images, as axxb-detect writes them.

    robot: the robot log ("image-name x y z qx qy qz qw" lines). camera: a Camera, an
    intrinsics file or a mapping (load_camera). target: a Target, a target JSON file, JSON text or a
    mapping (load_target). images: an image file or folder, or a sequence of them (a
    file named twice is read once); None (default) reads each robot line's image from
    ROBOT's folder (and an image in the folders of those that no line names is skipped,
    as one given would be).

    max_rms_px: images whose reprojection RMS is over it are skipped (None: none).
    ambiguity_ratio, ambiguity_px: a pose whose other planar solution's RMS is under
    ambiguity_ratio times the best one's, or under ambiguity_px, is flagged
    (Detection.ambiguous); reject_ambiguous skips such images instead.
    time: "name" (the last number in the image's file name) or "index" (the robot
    line's index among ROBOT's pose lines) for the stream's t. quat_tol: accepted
    | |q| - 1 | of the robot's quaternions (they are normalised). mount: written as the
    stream's '# mount:' header (Detections.header), for build/axxb's --mount auto.
    on_skip: for each image or robot line skipped, "warn" (DetectWarning, default; one
    of kind "ambiguous" too for each ambiguous pose kept, as the command notes it),
    "skip", "raise" (ImageError) or a callable f(Skipped); Detections.skipped lists them
    all in any case.

    Raises InputFileError when ROBOT, the camera or the target file cannot be used.
    """
    _check_options(max_rms_px, ambiguity_ratio, ambiguity_px, reject_ambiguous, time,
                   quat_tol)
    if mount is not None and (not isinstance(mount, str)
                              or mount not in ("eye-in-hand", "eye-to-hand")):
        raise ConfigError(f"mount={mount!r}: expected 'eye-in-hand', 'eye-to-hand' or None",
                          argument="mount")
    handle = _skip_handler(on_skip)
    cam = load_camera(camera)
    tgt = load_target(target)
    out = Detections(header=stream_header(cam, tgt, mount), mount=mount)
    for ev in iter_detections(robot, cam, tgt, images, max_rms_px=max_rms_px,
                              ambiguity_ratio=ambiguity_ratio, ambiguity_px=ambiguity_px,
                              reject_ambiguous=reject_ambiguous, time=time, quat_tol=quat_tol):
        if isinstance(ev, Skipped):
            out.skipped.append(ev)
            handle(ev)
        else:
            if ev.ambiguous and on_skip == "warn":  # as the command notes it on stderr
                warn_at_caller(_kept_ambiguous(ev))
            out.append(ev)
    return out


def write_stream(detections: Union[Detections, Iterable[Detection]],
                 file: Union[PathLike, IO[str]]) -> None:
    """Write samples as the pose stream (with Detections' header lines, if any)."""
    header = detections.header if isinstance(detections, Detections) else []
    text = "".join(h + "\n" for h in header) + "".join(d.line() + "\n" for d in detections)
    if isinstance(file, (str, os.PathLike)):
        with open(file, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
    else:
        file.write(text)


# ---------------------------------------------------------------------------------------
# The command

EXIT_OK, EXIT_NONE, EXIT_USAGE = 0, 1, 2

_DESCRIPTION = """\
Find a calibration target in each image, solve its pose T_camera_target, and write
the pose stream of build/axxb on standard output: for each line of ROBOT, in ROBOT's
order, "t  T_base_gripper  T_camera_target" (x y z qx qy qz qw each, metres), with
the image's reprojection RMS as a trailing comment. The whole calibration is

  axxb-detect --camera CAMERA --target TARGET --robot ROBOT | axxb

ROBOT has one line an image: "image-name x y z qx qy qz qw", the robot's
T_base_gripper (flange in base) when the image was taken; images are looked up in
ROBOT's folder unless IMAGEs (files or folders) are given, then matched by path or
file name. CAMERA: axxb's camera.json, OpenCV FileStorage YAML/XML (camera_matrix,
distortion_coefficients) or ROS camera_info YAML. TARGET: a JSON file (or text):

  {"type": "chessboard", "inner_corners": [9, 6], "square_m": 0.025}
  {"type": "charuco", "squares": [7, 5], "square_m": 0.04, "marker_m": 0.03,
   "dictionary": "DICT_5X5_100"}
  {"type": "aruco", "dictionary": "DICT_4X4_50", "id": 7, "size_m": 0.05}
  {"type": "apriltag", "family": "36h11", "size_m": 0.048}

(docs/detect.md has the whole schema and the target frames.)

An image that cannot be read, where the target is not found, whose RMS is over
--max-rms, a ROBOT line that is malformed or names no image, an IMAGE (or without
IMAGEs, an image beside those ROBOT names) that no ROBOT line names: each is reported
on stderr as "axxb-detect: NAME: reason" and skipped; the other lines are exactly
what they are without it. A pose whose two planar solutions fit about equally is
written with "ambiguous" in its comment and noted on stderr (--reject-ambiguous
skips it instead).
"""

_EPILOG = """\
examples:
  axxb-detect --camera camera.json --target target.json --robot robot.txt | axxb
  axxb-detect --camera ost.yaml --target board.json --robot poses.txt shots/ > s.txt
  axxb-detect --mount eye-to-hand --camera camera.json \\
      --target '{"type":"apriltag","family":"36h11","size_m":0.048}' \\
      --robot robot.txt | axxb --format text

exit status: 0 at least one sample was written, 1 none was (every image skipped, or
the output could not be written), 2 usage error (bad option; CAMERA, TARGET or
ROBOT missing or invalid), 130 interrupted.
"""


def _number(least: float, strict: bool) -> Callable[[str], float]:
    """An argparse type: a float >= least (> least when strict)."""
    def parse(text: str) -> float:
        v = decimal(text)  # as ROBOT's numbers: float() would take "1_0" or "١"
        if v is None:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number")
        if not (math.isfinite(v) and (v > least if strict else v >= least)):
            raise argparse.ArgumentTypeError(f"{text} is not a finite number "
                                             f"{'>' if strict else '>='} {least:g}")
        return v
    return parse


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> Any:  # argparse's own exit status is 2 as well
        self.print_usage(sys.stderr)
        sys.stderr.write(f"{PROG}: {message}\n")
        sys.exit(EXIT_USAGE)


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    p = _Parser(prog=PROG, description=_DESCRIPTION, epilog=_EPILOG,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("images", nargs="*", metavar="IMAGE",
                   help="image files or folders (default: the images ROBOT names, in its "
                        "folder)")
    p.add_argument("--camera", required=True, metavar="CAMERA", help="intrinsics file")
    p.add_argument("--target", required=True, metavar="TARGET",
                   help="target JSON file, or JSON text beginning with '{'")
    p.add_argument("--robot", required=True, metavar="ROBOT",
                   help="robot log: 'image-name x y z qx qy qz qw' lines")
    p.add_argument("--mount", choices=("eye-in-hand", "eye-to-hand"),
                   help="write a '# mount: ...' header, which axxb's --mount auto takes")
    p.add_argument("--max-rms", type=_number(0.0, True), default=DEFAULT_MAX_RMS_PX, metavar="PX",
                   help="reject images whose reprojection RMS is over PX pixels, > 0 "
                        f"(default {DEFAULT_MAX_RMS_PX:g})")
    p.add_argument("--ambiguity-ratio", type=_number(1.0, False), default=AMBIGUITY_RATIO,
                   metavar="R",
                   help="flag a pose whose other planar solution's RMS is under R times "
                        f"the best one's, >= 1 (default {AMBIGUITY_RATIO:g})")
    p.add_argument("--ambiguity-px", type=_number(0.0, False), default=AMBIGUITY_PX, metavar="PX",
                   help="flag it too when the other solution's RMS is under PX pixels, "
                        f">= 0 (default {AMBIGUITY_PX:g}; matters for single markers)")
    p.add_argument("--reject-ambiguous", action="store_true",
                   help="skip flagged poses instead of writing them")
    p.add_argument("--time", choices=("name", "index"), default="name",
                   help="t of each line: the last number in the image's file name (default; "
                        "the robot line's index for names without one) or the index: the "
                        "line's among ROBOT's lines that are not blank or a comment, a "
                        "malformed line counted (no line's t depends on another's being "
                        "skipped)")
    p.add_argument("--quat-tol", type=_number(0.0, False), default=1e-3, metavar="TOL",
                   help="largest | |q| - 1 | of ROBOT's quaternions, which are then "
                        "normalised, >= 0 (default 0.001)")
    p.add_argument("--progress", action="store_true",
                   help="a live status line on stderr (images done, samples, skipped, rate)")
    p.add_argument("--version", action="version", version=f"{PROG} (axxb {__version__})")
    return p


# The --progress line's period, s: on a terminal, redrawn in place; to a file or a
# pipe (a log), whole lines, as build/axxb writes them (PROGRESS_LOG_PERIOD there).
PROGRESS_PERIOD = 0.2
PROGRESS_LOG_PERIOD = 10.0


def _is_terminal(f: IO[str]) -> bool:
    try:
        return f.isatty()
    except (AttributeError, ValueError):  # a stand-in without isatty, or closed
        return False


class _Progress:
    """The --progress line: on a terminal, redrawn in place at most five times a second
    and broken before any other message so the two never share a line; elsewhere a
    whole line every PROGRESS_LOG_PERIOD seconds, and one at the end."""

    def __init__(self, enabled: bool, total: int, err: IO[str]) -> None:
        self.enabled = enabled
        self.total = total
        self.err = err
        self.tty = _is_terminal(err)
        self.start = self.last = _time.monotonic()
        self.dirty = False
        self.done = self.written = self.skipped = 0

    def tick(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = _time.monotonic()
        period = PROGRESS_PERIOD if self.tty else PROGRESS_LOG_PERIOD
        if not force and now - self.last < period:
            return
        rate = self.done / (now - self.start) if now > self.start else 0.0
        lead, tail = ("\r", "   ") if self.tty else ("", "\n")
        self.err.write(f"{lead}{PROG}: {self.done}/{self.total} robot lines, {self.written} "
                       f"samples, {self.skipped} skipped, {rate:.1f} images/s{tail}")
        self.err.flush()
        self.last = now
        self.dirty = self.tty

    def brk(self) -> None:
        if self.dirty:
            self.err.write("\n")
            self.dirty = False


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The axxb-detect command; returns its exit status (see --help)."""
    args = _parser().parse_args(argv)
    out, err = sys.stdout, sys.stderr
    if err is None:  # started with 2>&-: the messages go nowhere, the stream is written
        err = open(os.devnull, "w")
    try:
        cam = load_camera(args.camera)
        tgt = load_target(args.target)
        # the robot file is read twice (here for the count); a bad one fails before output
        total = len(read_robot(args.robot, quat_tol=args.quat_tol, on_bad_line=lambda *a: None))
    except InputFileError as e:
        err.write(f"{PROG}: {e}\n")
        return EXIT_USAGE
    if out is None:  # started with >&-: Python has no sys.stdout at all
        err.write(f"{PROG}: cannot write the stream: the standard output is closed\n")
        return EXIT_NONE
    prog = _Progress(args.progress, total, err)
    written = skipped = 0
    try:
        for line in stream_header(cam, tgt, args.mount):
            out.write(line + "\n")
        events = iter_detections(args.robot, cam, tgt, args.images or None,
                                 max_rms_px=args.max_rms, ambiguity_ratio=args.ambiguity_ratio,
                                 ambiguity_px=args.ambiguity_px,
                                 reject_ambiguous=args.reject_ambiguous, time=args.time,
                                 quat_tol=args.quat_tol)
        for ev in events:
            if isinstance(ev, Skipped):
                prog.brk()
                err.write(ev.message + "\n")
                err.flush()
                skipped += 1
                if ev.robot_line is not None and ev.kind != "bad_robot_line":
                    prog.done += 1
            else:
                if ev.ambiguous:
                    prog.brk()
                    err.write(f"{_kept_ambiguous(ev)}\n")
                out.write(ev.line() + "\n")
                out.flush()  # axxb-detect | axxb calibrates as the images come
                written += 1
                prog.done += 1
            prog.skipped = skipped
            prog.written = written
            prog.tick()
        prog.tick(force=True)
        prog.brk()
        out.flush()
    except BrokenPipeError:
        # the reader went away: nothing more to say, and the interpreter's flush of
        # stdout at exit must not fail again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_NONE
    except OSError as e:  # the output cannot be written (a full disk, /dev/full)
        prog.brk()
        err.write(f"{PROG}: cannot write the stream: {e.strerror or e}\n")
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_NONE
    except KeyboardInterrupt:
        prog.brk()
        return 130
    if skipped:
        err.write(f"{PROG}: {written} samples written, {skipped} skipped\n")
    if written == 0:
        err.write(f"{PROG}: no sample written\n")
        return EXIT_NONE
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
