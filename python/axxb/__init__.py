"""axxb: online hand-eye calibration (AX = XB), over the axxb C99 library.

Conventions (those of include/axxb.h and of OpenCV's calibrateHandEye):

- T_a_b is the pose of frame b in frame a, a 4x4 rigid transform (row-major ndarray,
  metres). Angles are radians, except in keyword arguments whose names end in _deg.
- Per sample: T_base_gripper (flange in robot base, as the controller reports it) and
  T_camera_target (target in the camera, as solvePnP returns it).
- X: eye-in-hand (camera on the gripper) X = T_gripper_camera; eye-to-hand (camera
  fixed, target on the gripper) X = T_base_camera.

Entry points:

    Calibrator(**config)          online: push(T_base_gripper, T_camera_target, t=None)
    calibrate(T_bg, T_ct, **config)            batch: (N, 4, 4) arrays -> Estimate (fused
                                  mode: refined over the whole batch, est.batch a BatchFit;
                                  batch_refine=False for the online estimate alone)
    calibrate_hand_eye(R_g2b, t_g2b, R_t2c, t_t2c, **config)   cv2.calibrateHandEye's form
    read_stream(path_or_file, layout="quat")   samples of a text pose stream
    calibrate_file(path_or_file, **config)     a stream through the calibrator -> Estimate
    from_quat, to_quat, from_rvec, to_rvec     conversions by the C library's functions
    detect_poses(robot, camera, target, images=None)   target images -> samples (OpenCV;
                                  axxb.detect, the axxb-detect command; see its docstring)

config keywords: mount ("eye-in-hand" | "eye-to-hand"), mode ("fused", the default |
"paper" | "traditional"), alpha_deg, beta_deg, max_translation (m), search_cap,
orthonormal_tol, min_conditioning, for fused mode keyframe_deg, gate_beta_deg,
gate_sigmas, refine, and for camera poses from odometry camera_input ("poses" |
"motions") and unknown_scale; defaults in axxb.DEFAULTS. Errors derive from axxb.Error (see
axxb.InvalidInputError, ConfigError, DegenerateError, SolverError, StreamError).

The raw cffi layer is axxb._axxb (ffi, lib): the C API one to one.

axxb.detect's names (detect_poses, detect_target, load_camera, load_target, read_robot,
Camera, Target, Detection, Detections, DetectError, InputFileError, ImageError,
DetectWarning) are attributes of axxb too, loaded at first use: OpenCV is needed only
by them, and `import axxb` does not load the module.
"""
import typing as _typing

from ._axxb import ffi as _ffi
from ._axxb import lib as _lib
from ._core import (CAMERA_INPUTS, DEFAULTS, MODES, MOUNTS, BatchFit, Calibrator, Estimate, PushResult,
                    calibrate)
from ._errors import (ChangeWarning, ConfigError, ConfigWarning, DegenerateError, Error,
                      InvalidInputError, SolverError, StreamError, StreamWarning, UnitWarning,
                      status_name, strerror)
from ._opencv import calibrate_hand_eye
from ._stream import LAYOUTS, Sample, calibrate_file, read_stream
from ._tf import DEFAULT_QUAT_TOL, check_pose, from_quat, from_rvec, to_quat, to_rvec

#: axxb.detect's names that axxb exports (see __getattr__).
_DETECT_NAMES = (
    "detect_poses", "iter_detections", "detect_target", "load_camera", "load_target",
    "read_robot", "write_stream", "Camera", "Target", "Detection", "Detections", "Skipped",
    "TargetPose", "DetectError", "InputFileError", "ImageError", "DetectWarning",
)


if _typing.TYPE_CHECKING:
    # what a type checker reads of the names loaded lazily below; never run
    from .detect import (Camera, Detection, Detections, DetectError, DetectWarning,
                         ImageError, InputFileError, Skipped, Target, TargetPose,
                         detect_poses, detect_target, iter_detections, load_camera,
                         load_target, read_robot, write_stream)
else:
    def __getattr__(name: str) -> object:
        # PEP 562: axxb.detect (and through it OpenCV, at its first call) only when used;
        # hidden from type checkers, to which it would make a misspelt name an object
        if name in _DETECT_NAMES:
            from . import detect

            return getattr(detect, name)
        raise AttributeError(f"module 'axxb' has no attribute {name!r}")


def __dir__() -> list:
    return sorted(set(globals()) | set(_DETECT_NAMES))


__version__ = f"{_lib.AXXB_VERSION_MAJOR}.{_lib.AXXB_VERSION_MINOR}.{_lib.AXXB_VERSION_PATCH}"
#: The least-squares back end compiled into this build: "lapack" (default) or "builtin"
#: (AXXB_BACKEND=builtin at build time, as for the Makefile).
BACKEND: str = _ffi.string(_lib.axxbpy_backend()).decode("ascii")

__all__ = [
    "BatchFit",
    "Calibrator",
    "Estimate",
    "PushResult",
    "calibrate",
    "calibrate_hand_eye",
    "read_stream",
    "calibrate_file",
    "Sample",
    "LAYOUTS",
    "MOUNTS",
    "MODES",
    "CAMERA_INPUTS",
    "DEFAULTS",
    "DEFAULT_QUAT_TOL",
    "from_quat",
    "to_quat",
    "from_rvec",
    "to_rvec",
    "check_pose",
    "Error",
    "InvalidInputError",
    "ConfigError",
    "DegenerateError",
    "SolverError",
    "StreamError",
    "StreamWarning",
    "UnitWarning",
    "ConfigWarning",
    "ChangeWarning",
    "strerror",
    "status_name",
    "BACKEND",
    "__version__",
    *_DETECT_NAMES,
]
