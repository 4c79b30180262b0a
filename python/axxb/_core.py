"""The calibrator, its estimate, and the batch entry point calibrate()."""
from __future__ import annotations

import copy
import functools
import math
import numbers
import struct
import sys
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike

from ._arrays import Flag, IntNumber, RealNumber, as_pose, as_poses, as_real_array, real_scalar
from ._axxb import ffi, lib
from ._errors import (ChangeWarning, ConfigError, ConfigWarning, InvalidInputError,
                      UnitWarning, from_status, orthonormal_hint, status_name, warn_at_caller)
from ._fielddoc import documented

__all__ = [
    "MOUNTS",
    "MODES",
    "DEFAULTS",
    "Estimate",
    "PushResult",
    "Calibrator",
    "calibrate",
]

#: Python names of the mounts -> C enum values.
_MOUNT_VALUES: Dict[str, int] = {
    "eye-in-hand": lib.AXXB_EYE_IN_HAND,  # camera on the gripper: X = T_gripper_camera
    "eye-to-hand": lib.AXXB_EYE_TO_HAND,  # camera fixed: X = T_base_camera
}
#: Python names of the modes -> C enum values. A new C mode is one line here (and its
#: enum name in the cdef of axxb_build.py).
_MODE_VALUES: Dict[str, int] = {
    "paper": lib.AXXB_MODE_PAPER,  # the seed's Algorithm I: selected motion pairs
    "traditional": lib.AXXB_MODE_TRADITIONAL,  # Eq. (7) on consecutive motions
    "fused": lib.AXXB_MODE_FUSED,  # gated samples, joint solve with covariance (default)
}
#: What T_camera_target holds (axxb_camera_input): absolute camera poses, or the camera
#: motion from the previous sample (a visual-odometry front end's output).
_CAMERA_INPUT_VALUES: Dict[str, int] = {
    "poses": lib.AXXB_CAMERA_POSES,
    "motions": lib.AXXB_CAMERA_MOTIONS,
}
MOUNTS = tuple(_MOUNT_VALUES)
MODES = tuple(_MODE_VALUES)
CAMERA_INPUTS = tuple(_CAMERA_INPUT_VALUES)


def _c_default_config() -> Any:
    cfg = ffi.new("axxb_config *")
    lib.axxb_config_default(cfg)
    return cfg


_C_DEFAULT = _c_default_config()


def _nice_deg(rad: float) -> float:
    """rad in degrees, rounded to 12 places when that converts back to the same bits."""
    deg = math.degrees(rad)
    short = round(deg, 12)
    return short if math.radians(short) == rad else deg


def _name_of(table: Mapping[str, int], value: int) -> str:
    for k, v in table.items():
        if v == value:
            return k
    raise AssertionError(f"C default {value} has no Python name")  # pragma: no cover


# The library's defaults (axxb_config_default) in Python's keyword names and units:
# degrees in the *_deg keywords, metres for max_translation. _set_field compares with
# this private dict; users read the read-only view DEFAULTS, so that assigning to it
# cannot change what an explicit keyword means.
_DEFAULTS: Dict[str, Any] = {
    "mount": _name_of(_MOUNT_VALUES, _C_DEFAULT.mount),
    "mode": _name_of(_MODE_VALUES, _C_DEFAULT.mode),
    "alpha_deg": _nice_deg(_C_DEFAULT.min_axis_angle_rad),
    "beta_deg": _nice_deg(_C_DEFAULT.min_rotation_rad),
    "max_translation": float(_C_DEFAULT.max_translation_m),
    "search_cap": int(_C_DEFAULT.search_cap),
    "orthonormal_tol": float(_C_DEFAULT.orthonormal_tol),
    "min_conditioning": float(_C_DEFAULT.min_pair_conditioning),
    "keyframe_deg": _nice_deg(_C_DEFAULT.fused_keyframe_rotation_rad),
    "gate_beta_deg": _nice_deg(_C_DEFAULT.fused_min_rotation_rad),
    "gate_sigmas": float(_C_DEFAULT.fused_gate_sigmas),
    "refine": bool(_C_DEFAULT.fused_refine),
    "camera_input": _name_of(_CAMERA_INPUT_VALUES, _C_DEFAULT.camera_input),
    "unknown_scale": bool(_C_DEFAULT.unknown_scale),
}
#: The library's defaults (axxb_config_default) in Python's keyword names and units:
#: degrees in the *_deg keywords, metres for max_translation. Read-only.
DEFAULTS: Mapping[str, Any] = MappingProxyType(_DEFAULTS)

# keyword -> (C field, conversion to C units)
_FLOAT_FIELDS = {
    "alpha_deg": ("min_axis_angle_rad", math.radians),
    "beta_deg": ("min_rotation_rad", math.radians),
    "max_translation": ("max_translation_m", float),
    "orthonormal_tol": ("orthonormal_tol", float),
    "min_conditioning": ("min_pair_conditioning", float),
    "keyframe_deg": ("fused_keyframe_rotation_rad", math.radians),
    "gate_beta_deg": ("fused_min_rotation_rad", math.radians),
    "gate_sigmas": ("fused_gate_sigmas", float),
}


#: The keywords only some modes read -> those modes (tools/axxb.c, mode_flags).
_READ_BY: Mapping[str, Tuple[str, ...]] = {
    "alpha_deg": ("paper",),
    "beta_deg": ("paper",),
    "search_cap": ("paper",),
    "max_translation": ("paper", "fused"),
    "min_conditioning": ("paper", "traditional"),
    "keyframe_deg": ("fused",),
    "gate_beta_deg": ("fused",),
    "gate_sigmas": ("fused",),
    "refine": ("fused",),
}


def _warn_unread(settings: Mapping[str, Any]) -> None:
    """A ConfigWarning for each keyword off its default that the mode does not read."""
    for key, modes in _READ_BY.items():
        if settings["mode"] not in modes and settings[key] != _DEFAULTS[key]:
            warn_at_caller(ConfigWarning(
                f"{key}={settings[key]!r} has no effect in mode={settings['mode']!r}"))


#: The keywords that name one of a few values -> (C field, Python name -> C value).
_CHOICE_FIELDS: Dict[str, Tuple[str, Mapping[str, int]]] = {
    "mount": ("mount", _MOUNT_VALUES),
    "mode": ("mode", _MODE_VALUES),
    "camera_input": ("camera_input", _CAMERA_INPUT_VALUES),
}
_SEARCH_CAP_RANGE = "an integer in [1, 2**32 - 1]"  # C: >= 1; the field is a uint32_t


def _c_accepts(c_field: str, value: float) -> bool:
    """Does axxb_init accept the default configuration with c_field = value?"""
    cfg = _c_default_config()
    setattr(cfg, c_field, value)
    return lib.axxb_init(ffi.new("axxb_calib *"), cfg) == lib.AXXB_OK


def _bits(x: float) -> int:
    return int(struct.unpack("<Q", struct.pack("<d", x))[0])


def _double(bits: int) -> float:
    return float(struct.unpack("<d", struct.pack("<Q", bits))[0])


def _edge(accepts: Callable[[float], bool], good: float, bad: float) -> float:
    """The accepted double nearest bad, between good (accepted) and bad (refused), both
    >= 0: bisection on the bit patterns, which are ordered as the doubles are."""
    g, b = _bits(good), _bits(bad)
    while abs(g - b) > 1:
        m = (g + b) // 2
        if accepts(_double(m)):
            g = m
        else:
            b = m
    return _double(g)


def _rounder(x: float, toward: float) -> bool:
    """Is the double next to x (toward `toward`) a rounder number than x? Then x is the
    closed form of an open end (C writes "< 1" as <= 1 - 2**-53)."""
    return len(repr(math.nextafter(x, toward))) < len(repr(x))


def _float_range(key: str) -> str:
    """The range axxb_init accepts for a float keyword, in the keyword's units, for
    messages: probed from the library (at an error only) rather than restated here, so
    that it follows the C library's ranges wherever they change."""
    c_field, _conv = _FLOAT_FIELDS[key]
    accepts = functools.partial(_c_accepts, c_field)
    unit = math.degrees if key.endswith("_deg") else float
    default = getattr(_C_DEFAULT, c_field)
    tiny = 5e-324  # the least positive double
    zero_alone = accepts(0.0) and not accepts(tiny)  # gate_sigmas: 0 switches it off
    if accepts(tiny):
        lo, lo_open = 0.0, not accepts(0.0)
    else:
        lo = _edge(accepts, default, tiny)
        lo_open = _rounder(lo, -math.inf)
        lo = math.nextafter(lo, -math.inf) if lo_open else lo
    if accepts(sys.float_info.max):
        text = f"> {unit(lo):g}" if lo_open else f">= {unit(lo):g}"
    else:
        hi = _edge(accepts, default, sys.float_info.max)
        hi_open = _rounder(hi, math.inf)
        hi = math.nextafter(hi, math.inf) if hi_open else hi
        text = (f"in {'(' if lo_open else '['}{unit(lo):g}, {unit(hi):g}"
                f"{')' if hi_open else ']'}")
    if zero_alone:
        text += ", or 0"
    # an infinity is refused by every field, but "> 0" alone says that it is accepted
    finite = "finite " if accepts(sys.float_info.max) and not accepts(math.inf) else ""
    return ("degrees " if key.endswith("_deg") else f"a {finite}number ") + text


def _range_text(key: str) -> Optional[str]:
    """What a keyword's valid values are, for a message, or None (no range)."""
    if key in _FLOAT_FIELDS:
        return _float_range(key)
    if key == "search_cap":
        return _SEARCH_CAP_RANGE
    return None  # pragma: no cover - only the numeric keywords have ranges


def _short_repr(value: Any, limit: int = 40) -> str:
    text = repr(value)  # 10**400 has 401 digits: the message needs the first few
    return text if len(text) <= limit else text[:limit] + "..."


def _out_of_range(key: str, value: Any) -> ConfigError:
    """ConfigError (status bad_config) for a keyword's value out of the library's range."""
    err = from_status(lib.AXXB_ERR_BAD_CONFIG, argument=key,
                      detail=f"{key}={_short_repr(value)}; expected {_range_text(key)}")
    assert isinstance(err, ConfigError)
    return err


def _set_field(cfg: Any, key: str, value: Any) -> None:
    """Store one keyword into an axxb_config, with type checks (ranges are C's)."""
    if key in _CHOICE_FIELDS:
        c_field, table = _CHOICE_FIELDS[key]
        # isinstance first: an unhashable value (a list) cannot even be looked up
        if not isinstance(value, str) or value not in table:
            raise ConfigError(f"{key}={value!r}: expected one of "
                              f"{', '.join(map(repr, table))}", argument=key)
        setattr(cfg, c_field, table[value])
    elif key == "search_cap":
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ConfigError(f"search_cap={value!r}: expected {_SEARCH_CAP_RANGE}",
                              argument=key)
        if not 0 <= int(value) <= 0xFFFFFFFF:  # 0 fits the field: C refuses it
            raise _out_of_range(key, value)
        cfg.search_cap = int(value)
    elif key in ("refine", "unknown_scale"):
        if not isinstance(value, (bool, np.bool_)):
            raise ConfigError(f"{key}={value!r}: expected True or False", argument=key)
        setattr(cfg, "fused_refine" if key == "refine" else "unknown_scale", 1 if value else 0)
    elif key in _FLOAT_FIELDS:
        if real_scalar(value) is None:
            raise ConfigError(f"{key}={value!r}: expected a real number", argument=key)
        c_field, conv = _FLOAT_FIELDS[key]
        try:
            # The default goes in as C's own bits (degrees -> radians need not round-trip).
            c_value = getattr(_C_DEFAULT, c_field) if value == _DEFAULTS[key] else conv(value)
        except OverflowError:  # an int beyond the doubles
            raise _out_of_range(key, value) from None
        setattr(cfg, c_field, c_value)
    else:  # pragma: no cover - keyword-only signatures catch this first
        raise TypeError(f"unknown configuration keyword {key!r}")


def _make_config(settings: Mapping[str, Any]) -> Any:
    """A checked axxb_config from Python keywords; ConfigError names the first bad one."""
    cfg = _c_default_config()
    for key, value in settings.items():
        _set_field(cfg, key, value)
    probe = ffi.new("axxb_calib *")
    if lib.axxb_init(probe, cfg) == lib.AXXB_OK:
        return cfg
    # Name the culprit without restating C's ranges here: try each keyword alone.
    for key, value in settings.items():
        one = _c_default_config()
        _set_field(one, key, value)
        if lib.axxb_init(probe, one) != lib.AXXB_OK:
            raise _out_of_range(key, value)
    raise from_status(lib.AXXB_ERR_BAD_CONFIG, detail=repr(dict(settings)))  # pragma: no cover


def _plain(settings: Mapping[str, Any]) -> Dict[str, Any]:
    """Checked settings as Python's own types (np.float32(20) -> 20.0, np.int64(5) -> 5,
    np.True_ -> True), so that repr, config and pickles show what a user would type."""
    out: Dict[str, Any] = {}
    for key, value in settings.items():
        if key in _FLOAT_FIELDS:
            value = float(value)
        elif key == "search_cap":
            value = int(value)
        elif key in ("refine", "unknown_scale"):
            value = bool(value)
        out[key] = value
    return out


def _tf_to_array(tf: Any) -> np.ndarray:
    """A copy of an axxb_tf as a 4x4 float64 ndarray."""
    return np.frombuffer(ffi.buffer(ffi.addressof(tf)), dtype=np.float64).reshape(4, 4).copy()


# axxb_contradiction's values by name, "rotations" for AXXB_CONTRADICTION_ROTATIONS, read
# from the enum itself so that one added to axxb.h cannot be missing.
_CONTRADICTIONS: Dict[int, str] = {
    value: name[len("AXXB_CONTRADICTION_"):].lower()
    for value, name in ffi.typeof("axxb_contradiction").elements.items()}


@documented
@dataclass(frozen=True)
class BatchFit:
    """What the batch refinement of calibrate (axxb_refine_batch) measured.

    The noise is per axis, one standard deviation, of a model in which each pose has an
    isotropic rotation and translation error of its own: the robot's rotation error is
    told from the camera's by how it moves the chain's translation through its lever.
    The robot's and the camera's translation errors enter a recording alike, so only
    their sum is measured (trans_m = sqrt(robot^2 + camera^2))."""

    #: "ok", or why the online estimate was kept: "too_few_motions" (fewer than 50
    #: samples in the fit: from fewer, the noise it measures is too uncertain for the
    #: weighted fit to beat the online estimate), "solver_failed" (the fit's system was
    #: not positive definite, or it did not converge in 30 steps: data no pose chain
    #: fits). The counts and iterations are set either way.
    status: str
    robot_rot_deg: Optional[float] = None
    camera_rot_deg: Optional[float] = None
    trans_m: Optional[float] = None
    #: samples in the final fit, and those left out: their chains disagreed beyond the
    #: measured noise (chi-square of 6 degrees of freedom over AXXB_BATCH_CHI2, 27.86)
    samples_used: Optional[int] = None
    samples_rejected: Optional[int] = None
    #: the previous sample again, bit for bit (a logger holding its value): left out,
    #: as the online calibrator leaves its "repeat"s out
    samples_repeated: Optional[int] = None
    iterations: Optional[int] = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def _g3(value: Optional[float]) -> str:
    return "None" if value is None else f"{value:.3g}"  # None: a sigma unknown


@documented
@dataclass(frozen=True, eq=False, repr=False)
class Estimate:
    """One estimate of the hand-eye transform X, as the C library reports it.

    X is T_gripper_camera (eye-in-hand) or T_base_camera (eye-to-hand), a 4x4 float64
    ndarray (row-major, metres), a copy owned by this object and read-only, as its other
    arrays are (rotation and translation are writable copies). It is fully determined by
    the data only when status == "ok" (the property ok); otherwise status names why not,
    and X holds what the data do determine (include/axxb.h, axxb_estimate.status):

    too_few_motions  no calibration yet: X is the identity placeholder, not an estimate
    no_axis_translation (fused) every rotation is about one axis, unobservable_axis, and
                     the translations fix the rotation about it (planar motion, as a
                     SCARA arm's): X is determined but for its translation along the axis
    parallel_axes    (fused) every rotation is about one axis, and the translations do
                     not fix the rotation about it (one joint turning alone): X's rotation
                     but about the axis is determined, its translation is not (with
                     unknown_scale: the rotation's determined part only)
    no_rotation      (fused) pure translations: X's rotation is determined, its
                     translation is not
    no_motion        (fused) no rotation and translations along one line at most:
                     nothing is determined (X is what it held before, the identity at
                     first)
                     These three are judged against the noise: a spread of the rotations
                     under about 100 times the square of residual_rot_rad (set with
                     them) is noise, so rotation noise of degrees a pose hides any motion
    no_scale         (unknown_scale) the camera translations never excite the scale:
                     X's rotation is determined; its translation is not (the last
                     determined one, or 0), nor the scale. paper and traditional report
                     it only before their first calibration
    inconsistent     (fused) the data contradict A X = X B: rotation residuals beyond any
                     sensor's noise (residual_rot_rad over 0.07 rad), translation
                     residuals over a quarter of the camera translations' spread and 5%
                     of their RMS (camera translations in another unit than the
                     robot's, quaternions read w first; never with unknown_scale), or
                     (camera poses as input) a gate that has rejected more samples than
                     it accepted (X then holds the estimate of the accepted ones, not to
                     be trusted). The usual causes: the wrong mount, a transform
                     inverted (T_target_camera for T_camera_target), or millimetres
                     against metres; contradiction says which data contradict it
    """

    X: np.ndarray
    #: "ok" exactly when X is determined by the data (fused mode; paper and traditional,
    #: the seed's methods, say ok whenever a pair of motions passed their rules, and
    #: test neither the mount nor how well the pair fixes X); else axxb_status_name of
    #: why not.
    status: str
    #: 1-based index, among valid samples since init/reset, of the sample that made X
    #: (0 when there is no estimate).
    sample: int
    #: Calibrations made since init/reset: X's reported with status "ok" (paper and
    #: traditional: each accepted motion pair solved; fused: each solve of the
    #: statistics that came out ok and was not overruled by the gate's counts).
    calibrations: int
    #: Paper and traditional: how well the pair's two motions agree with X, the larger,
    #: over both motions, of the angle (radians) and the translation norm (metres) of
    #: (A X)^-1 (X B). Fused: the residual scales per component over all samples in the
    #: statistics (consistency_* are the medians of |A X - X B| over motions); with
    #: parallel_axes, no_rotation and no_motion, residual_rot_rad is about the one
    #: their rotations were judged against (include/axxb.h).
    residual_rot_rad: float
    residual_trans_m: float
    #: Paper and traditional: sigma_8 of the pair's 18x9 rotation block over its largest
    #: possible value 2 sqrt 2 (unit-free, in [0, 1]). 0 in fused mode.
    pair_conditioning: float
    #: Mount and mode of the calibrator that made it.
    mount: str
    mode: str
    #: The time stamp passed with the sample that made X, whatever the status (None
    #: when none was given, or no sample made one: sample == 0).
    t: Optional[float] = None
    #: Fused mode, status ok (None otherwise): the 6x6 covariance of X in its tangent
    #: space X = (exp([phi]x) R, t + dt), order (phi rad, dt m). None also when unknown:
    #: an X fitted exactly by three samples (gate_sigmas=0) leaves no residual to
    #: measure the noise by (the C library's diagonal is infinite, the CLI's sigmas null).
    covariance: Optional[np.ndarray] = field(default=None)
    #: Fused mode, status ok: the predicted RMS rotation error angle (deg) and RMS
    #: translation error norm (m), from the covariance (None when unknown, as it).
    sigma_rot_deg: Optional[float] = None
    sigma_trans_m: Optional[float] = None
    #: Fused mode: the consistency residual, medians over the motions between the
    #: keyframes in the statistics of the angle (deg) and translation norm (m) of
    #: (A X)^-1 (X B).
    consistency_rot_deg: Optional[float] = None
    consistency_trans_m: Optional[float] = None
    #: Fused mode: the samples in the statistics.
    samples_accepted: Optional[int] = None
    #: Fused mode: samples the outlier gate rejected by the screw test and by the
    #: residual test.
    rejected_screw: Optional[int] = None
    rejected_residual: Optional[int] = None
    #: Fused mode: keyframes voted out of the ring (and out of the statistics).
    keyframes_evicted: Optional[int] = None
    #: Fused mode: pending samples dropped from the ring never verified.
    pending_dropped: Optional[int] = None
    #: Fused mode: times statistics that contradicted A X = X B were summed again from
    #: the keyframe ring alone, dropping the samples that had left it.
    stats_restarts: Optional[int] = None
    #: unknown_scale=True only (None otherwise): the camera's length unit per metre
    #: (camera translations = scale x metric ones; 0 unless ok).
    scale: Optional[float] = None
    #: unknown_scale=True only: the scale's 1-sigma (fused mode; 0 in the others; None
    #: when unknown, as covariance).
    scale_sigma: Optional[float] = None
    #: camera_input="motions" only (None otherwise): the chains of camera motions
    #: broken by a refused or lost sample.
    chain_restarts: Optional[int] = None
    #: Fused mode with camera poses only (None otherwise): the times the stream changed
    #: under the calibrator (four samples in a row the gate rejected agreed with one
    #: another: the target, the camera or the base frame moved), after which it
    #: calibrates from them anew.
    stream_changes: Optional[int] = None
    #: Of those, the changes whose new samples the X held then did not fit (the camera
    #: moved on its mount, most likely).
    x_changes: Optional[int] = None
    #: The 1-based index of the first sample since the last change (0 before any): a
    #: batch refinement takes the samples from there.
    segment_start: Optional[int] = None
    #: status "inconsistent" only (None otherwise), which data contradict A X = X B
    #: (axxb_contradiction): "rotations" (no X fits them: the wrong mount, a transform
    #: inverted), "translations" (the rotations fit: camera translations in another
    #: unit than the robot's, quaternions in another order, or with every rotation
    #: about one axis the wrong mount) or "outliers" (camera poses: the gate rejected
    #: more samples than it accepted).
    contradiction: Optional[str] = None
    #: status "no_axis_translation" or "parallel_axes" (None otherwise): the unit axis
    #: every rotation is about, shape (3,), in the frame X maps into (gripper
    #: eye-in-hand, base eye-to-hand; axxb.h: "the frame of X's rotation output");
    #: translation along it is not determined (and with parallel_axes, the rotation
    #: about it, and so the translation, are not either).
    unobservable_axis: Optional[np.ndarray] = None
    #: calibrate and calibrate_hand_eye where they refine (fused mode, known scale,
    #: camera poses; not with batch_refine=False): the batch refinement's fit (None
    #: when none was tried). When
    #: its status is "ok", X, covariance and the sigmas are the refined ones; the other
    #: fields are the online run's.
    batch: Optional[BatchFit] = None

    def __post_init__(self) -> None:
        # frozen stops a field being rebound, not an array being written in place under
        # the status and sigmas that vouch for it: a read-only view (the caller's own
        # array, if one was passed, stays writable)
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray) and value.flags.writeable:
                view = value.view()
                view.flags.writeable = False
                object.__setattr__(self, f.name, view)

    def __setstate__(self, state: Dict[str, Any]) -> None:
        # pickle and deepcopy restore the fields without __init__, and arrays writable
        self.__dict__.update(state)
        self.__post_init__()

    @property
    def ok(self) -> bool:
        """True exactly when X is determined by the data (status == "ok")."""
        return self.status == "ok"

    @property
    def rotation(self) -> np.ndarray:
        """The 3x3 rotation of X (a copy)."""
        return self.X[:3, :3].copy()

    @property
    def translation(self) -> np.ndarray:
        """The translation of X, shape (3,), metres (a copy)."""
        return self.X[:3, 3].copy()

    def __repr__(self) -> str:
        X = np.array2string(self.X, precision=6, suppress_small=True, separator=", ",
                            prefix="         X=")
        fields = [f"status={self.status!r}", f"sample={self.sample}"]
        if self.contradiction is not None:
            fields.insert(1, f"contradiction={self.contradiction!r}")
        if self.t is not None:
            fields.append(f"t={self.t!r}")
        fields += [
            f"calibrations={self.calibrations}",
            f"mount={self.mount!r}",
            f"mode={self.mode!r}",
        ]
        lines = [", ".join(fields)]
        if self.ok and self.mode != "fused":
            lines.append(", ".join([
                f"residual_rot_rad={self.residual_rot_rad:.3g}",
                f"residual_trans_m={self.residual_trans_m:.3g}",
                f"pair_conditioning={self.pair_conditioning:.3g}",
            ]))
        if self.scale is not None:  # unknown_scale, in every mode (scale_sigma: fused only)
            lines.append(f"scale={self.scale:.6g}" if self.mode != "fused" else
                         f"scale={self.scale:.6g}, scale_sigma={_g3(self.scale_sigma)}")
        if self.mode == "fused":
            if self.ok:
                lines.append(f"sigma_rot_deg={_g3(self.sigma_rot_deg)}, "
                             f"sigma_trans_m={_g3(self.sigma_trans_m)}, "
                             f"consistency_rot_deg={self.consistency_rot_deg:.3g}, "
                             f"consistency_trans_m={self.consistency_trans_m:.3g}")
            lines.append(f"samples_accepted={self.samples_accepted}, "
                         f"rejected_screw={self.rejected_screw}, "
                         f"rejected_residual={self.rejected_residual}"
                         + (f", stats_restarts={self.stats_restarts}"
                            if self.stats_restarts else "")
                         + (f", stream_changes={self.stream_changes} (x_changes="
                            f"{self.x_changes}, segment_start={self.segment_start})"
                            if self.stream_changes else ""))
            # the noise these were judged against, as the CLI shows it: no_motion of a
            # robot that turned is what noise of degrees gives (include/axxb.h)
            if self.status in ("parallel_axes", "no_rotation", "no_motion") and \
                    np.isfinite(self.residual_rot_rad):
                lines.append(f"residual_rot_rad={self.residual_rot_rad:.3g}")
        if self.batch is not None:
            b = self.batch
            lines.append(f"batch: status={b.status!r}" if not b.ok else
                         f"batch: noise robot {b.robot_rot_deg:.3g} deg, camera "
                         f"{b.camera_rot_deg:.3g} deg, translation {b.trans_m:.3g} m a "
                         f"axis; samples_used={b.samples_used}, "
                         f"samples_rejected={b.samples_rejected}")
        if self.unobservable_axis is not None:
            axis = np.array2string(self.unobservable_axis, precision=6, suppress_small=True,
                                   separator=", ")
            lines.append(f"unobservable_axis={axis}")
        lines.append("X=" + X)
        return "Estimate(" + ",\n         ".join(lines) + ")"


@documented
@dataclass(frozen=True)
class PushResult:
    """What one accepted sample did (axxb_result), for users who want the detail."""

    #: 1-based index of the sample among valid samples since init/reset.
    sample: int
    #: axxb_outcome_name: "reference", "first_motion", "calibrated", "degenerate",
    #: "reject_rotation", "reject_translation" or "reject_axis" (paper, traditional);
    #: "pending", "accumulated", "calibrated", "reject_screw", "reject_residual" or
    #: "repeat" (the previous sample again, bit for bit: no new measurement) (fused).
    outcome: str
    #: The search cap was reached and this rejected sample became the new reference.
    search_restarted: bool
    #: This push made a new calibration (estimate.calibrations went up): outcome
    #: "calibrated", or in fused mode a sample that waits or was rejected while the
    #: solve it set off, of earlier samples it verified, made one.
    calibrated: bool
    #: "ok", or why a "degenerate" pair gave no calibration.
    solve_status: str
    #: The candidate motion from the reference to this sample: rotation angle (rad),
    #: translation norm (m), angle (rad) of its axis to the previous selected motion's.
    rotation_rad: float
    translation_m: float
    axis_angle_rad: float


def _outcome_name(o: int) -> str:
    return ffi.string(lib.axxb_outcome_name(o)).decode("ascii")


_OUTCOMES = tuple(_outcome_name(i) for i in range(lib.AXXB_OUTCOME_COUNT))


class Calibrator:
    """The online calibrator: push samples one by one (or in batches), read the estimate.

    All arguments are keywords (OpenCV's positional ``method`` is a known trap):

    mount             "eye-in-hand" (camera on the gripper; X = T_gripper_camera) or
                      "eye-to-hand" (camera fixed, target on the gripper; X = T_base_camera)
    mode              "fused" (the default: every sample that passes the outlier gate
                      enters statistics equal to the all-pairs cost, solved jointly with a
                      covariance), "paper" (the seed's Algorithm I: motions selected by
                      the rules below, each accepted motion solved with the previous one)
                      or "traditional" (consecutive motions, no selection; the rules are
                      ignored)
    alpha_deg         rule 1: min angle between the rotation axes of successive selected
                      motions, degrees in [0, 90]
    beta_deg          rule 2: min rotation angle of a motion, degrees in [0, 180]
    max_translation   rule 3: max translation norm of a robot motion, metres (> 0);
                      fused mode's gate tests only motions within it too (poses in
                      millimetres need it in millimetres: 2000)
    search_cap        samples searched for one motion before the search restarts (>= 1)
    orthonormal_tol   input rotations farther than this from orthonormal are rejected,
                      nearer ones re-orthonormalised; [0, 0.1]
    min_conditioning  a motion pair whose rotation block has sigma_8 below this times its
                      largest possible value (2 sqrt 2) is degenerate; in [1e-7, 1)
    camera_input      "poses" (T_camera_target, the default) or "motions" (the camera
                      motion from the previous sample, T_camera(k-1)_camera(k), as visual
                      odometry gives it; the first sample's is ignored; a refused sample
                      breaks the chain: see chain_break)
    unknown_scale     True: camera translations are known up to one global scale
                      (structure from motion, monocular odometry), estimated as
                      Estimate.scale (paper: the seed's Algorithm II; fused: one more
                      unknown of the joint solve)
    keyframe_deg      fused: a sample becomes a keyframe of the gate when it has rotated
                      this far from the newest one, degrees in (0, 180]
    gate_beta_deg     fused: rule 2 for the motions the gate tests, degrees in [0, 180]
    gate_sigmas       fused: the gate's test width in robust standard deviations, in
                      [3, 100] (axxb.h: AXXB_GATE_SIGMAS_MIN, _MAX), or 0 to switch
                      the gate off
    refine            fused: run the joint Gauss-Newton refinement (True) or stop at the
                      separable solution (False)

    Defaults are the C library's (axxb.DEFAULTS, read-only). A value of the wrong type
    or out of range raises ConfigError, whose message states the valid values (the
    ranges are read from the C library). A keyword the mode does not read, off its
    default (gate_sigmas with mode="paper", alpha_deg with mode="fused"), gives a
    ConfigWarning: it has no effect.

    Bad data (a pose, or a time stamp that is not a finite real number): push() raises
    InvalidInputError (a ValueError) with the C library's message and changes nothing:
    the calibrator goes on as if the sample had never been pushed, so a loop may catch
    the error and continue.

    copy.copy, copy.deepcopy and pickle give an independent calibrator in the same
    state, of the same class and with a subclass's attributes, which goes on bit for bit
    as the original would (a pickle loads only into a build of axxb with the same C
    layout: ValueError otherwise).

    Not thread-safe: use one Calibrator per thread, or a lock.
    """

    def __init__(
        self,
        *,
        mount: str = _DEFAULTS["mount"],
        mode: str = _DEFAULTS["mode"],
        alpha_deg: RealNumber = _DEFAULTS["alpha_deg"],
        beta_deg: RealNumber = _DEFAULTS["beta_deg"],
        max_translation: RealNumber = _DEFAULTS["max_translation"],
        search_cap: IntNumber = _DEFAULTS["search_cap"],
        orthonormal_tol: RealNumber = _DEFAULTS["orthonormal_tol"],
        min_conditioning: RealNumber = _DEFAULTS["min_conditioning"],
        keyframe_deg: RealNumber = _DEFAULTS["keyframe_deg"],
        gate_beta_deg: RealNumber = _DEFAULTS["gate_beta_deg"],
        gate_sigmas: RealNumber = _DEFAULTS["gate_sigmas"],
        refine: Flag = _DEFAULTS["refine"],
        camera_input: str = _DEFAULTS["camera_input"],
        unknown_scale: Flag = _DEFAULTS["unknown_scale"],
    ) -> None:
        settings = dict(
            mount=mount,
            mode=mode,
            alpha_deg=alpha_deg,
            beta_deg=beta_deg,
            max_translation=max_translation,
            search_cap=search_cap,
            orthonormal_tol=orthonormal_tol,
            min_conditioning=min_conditioning,
            keyframe_deg=keyframe_deg,
            gate_beta_deg=gate_beta_deg,
            gate_sigmas=gate_sigmas,
            refine=refine,
            camera_input=camera_input,
            unknown_scale=unknown_scale,
        )
        self._cfg = _make_config(settings)
        _warn_unread(settings)
        self._settings = _plain(settings)
        self._c = ffi.new("axxb_calib *")
        self._result = ffi.new("axxb_result *")
        self._est = ffi.new("axxb_estimate *")
        status = lib.axxb_init(self._c, self._cfg)
        assert status == lib.AXXB_OK  # _make_config checked it
        self._clear_python_state()

    def _clear_python_state(self) -> None:
        self._last: Optional[PushResult] = None
        # The time stamps of two samples (1-based index -> t; index 0: none): the last
        # one pushed, and the last one the estimate was made at. The estimate's sample
        # is always one just pushed (push, push_many) or the last pushed (refresh), so
        # these two are all that is needed to give every estimate its t.
        self._push_t: Tuple[int, Optional[float]] = (0, None)
        self._est_t: Tuple[int, Optional[float]] = (0, None)
        self._counts = [0] * lib.AXXB_OUTCOME_COUNT
        self._invalid = 0

    # ---- copies and pickles -------------------------------------------------------
    # The C calibrator holds no pointer (axxb_calib is plain data: a byte copy goes on
    # bit-identically), so a copy is a new allocation with the same bytes.
    def __copy__(self) -> "Calibrator":
        """An independent calibrator in the same state: the C state is copied (not
        shared), so each goes on, or is reset, without the other. A subclass's own
        attributes are shared, as copy.copy shares them."""
        new = type(self).__new__(type(self))
        new.__setstate__(self.__getstate__())
        return new

    def __deepcopy__(self, memo: Dict[int, Any]) -> "Calibrator":
        new = type(self).__new__(type(self))
        memo[id(self)] = new  # an attribute that refers back to self
        state = self.__getstate__()
        state["attributes"] = copy.deepcopy(state["attributes"], memo)
        new.__setstate__(state)
        return new

    def __getstate__(self) -> Dict[str, Any]:
        """The pickled state: the settings, the bytes of the C calibrator, the layout
        they were made by (sizeof(axxb_calib), version, ring capacity), and a
        subclass's own attributes."""
        return {
            "layout": _c_layout(),
            "settings": dict(self._settings),
            "c": bytes(ffi.buffer(self._c)),
            "python": (self._last, self._push_t, self._est_t, list(self._counts),
                       self._invalid),
            "attributes": {k: v for k, v in self.__dict__.items()
                           if k not in _CALIBRATOR_ATTRIBUTES},
        }

    def __setstate__(self, state: Dict[str, Any]) -> None:
        if state.get("layout") != _c_layout():
            raise ValueError(
                "Calibrator: cannot restore a calibrator pickled by another build of axxb "
                f"(its C state has layout {state.get('layout')}, this build's is "
                f"{_c_layout()}: sizeof(axxb_calib), version, AXXB_RING_CAP): push its "
                "samples again into a new Calibrator")
        c_state = state.get("c")
        size = ffi.sizeof("axxb_calib")
        # the layout matched, so a state of another length, or without the magic
        # axxb_init writes first (which every C call checks, by abort), was not made by
        # __getstate__: copying it would read past it, or abort at the next push
        if not isinstance(c_state, bytes) or len(c_state) != size or \
                c_state[:4] != bytes(ffi.buffer(_fresh_calib(), 4)):
            raise ValueError(
                "Calibrator: the pickled state is not a calibrator's (its C state is "
                f"{len(c_state) if isinstance(c_state, bytes) else type(c_state).__name__}"
                f" bytes, not {size} beginning with axxb_init's magic)")
        self._settings = dict(state["settings"])
        self._cfg = _make_config(self._settings)
        self._c = ffi.new("axxb_calib *")
        ffi.memmove(self._c, c_state, size)
        self._result = ffi.new("axxb_result *")
        self._est = ffi.new("axxb_estimate *")
        last, self._push_t, self._est_t, counts, self._invalid = state["python"]
        self._last = last
        self._counts = list(counts)
        self.__dict__.update(state.get("attributes", {}))

    # ---- configuration ------------------------------------------------------------
    @property
    def mount(self) -> str:
        return str(self._settings["mount"])

    @property
    def mode(self) -> str:
        return str(self._settings["mode"])

    @property
    def config(self) -> Dict[str, Any]:
        """The keywords this calibrator was made with (a copy)."""
        return dict(self._settings)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._settings.items())
        return f"Calibrator({args}) <{self.samples} samples, status {self._status()!r}>"

    # ---- pushing -------------------------------------------------------------------
    def push(self, T_base_gripper: Any, T_camera_target: Any,
             t: Optional[RealNumber] = None) -> Optional[Estimate]:
        """Push one sample: T_base_gripper (flange in robot base) and T_camera_target
        (target in the camera, as solvePnP gives it), 4x4 rigid transforms in metres.
        t is an optional time stamp (a finite real number), carried on the estimate it
        makes.

        Returns the new Estimate when this sample made a calibration, else None (see
        last_outcome for what it did). Raises InvalidInputError on bad data (shape,
        dtype, NaN/Inf, not rigid or not orthonormal within orthonormal_tol, reflection;
        a t that is not a finite real number: argument "t"); the calibrator is then
        unchanged (but for outcome_counts["invalid"], and the chain of camera motions
        breaking as for any refused sample) and last_result is None.
        """
        try:
            a, b, t_value = self._check_sample(T_base_gripper, T_camera_target, t)
        except InvalidInputError:
            self._refused()
            raise
        pa = ffi.from_buffer("axxb_tf *", a)
        pb = ffi.from_buffer("axxb_tf *", b)
        before = self._changes()
        status = lib.axxb_push(self._c, pa, pb, self._result)
        if status != lib.AXXB_OK:  # pragma: no cover - _check_sample made C's checks
            self._last = None
            self._invalid += 1
            raise self._push_error(status, pa, pb, None)
        r = self._result
        self._counts[r.outcome] += 1
        self._last = _push_result(r)
        self._pushed(int(r.sample), 1, None if t_value is None else [t_value],
                     int(r.estimate.sample))
        self._say_changes(before, r.estimate)
        if r.calibrated:
            return self._estimate_from(r.estimate)
        return None

    def _changes(self) -> Optional[Tuple[int, int]]:
        """(stream_changes, x_changes) of the current estimate; None without a change
        watch (the modes and inputs whose estimates have no stream_changes), which then
        costs a push no read of the estimate."""
        if self.mode != "fused" or self._settings["camera_input"] != "poses":
            return None
        e = self._current()
        return int(e.stream_changes), int(e.x_changes)

    def _say_changes(self, before: Optional[Tuple[int, int]], e: Any) -> None:
        """A ChangeWarning when the change watch called changes since before (_changes):
        the estimate starts again from them, and the samples before are in none later
        (calibrate_hand_eye's X, say, is of the new segment's samples only)."""
        if before is None:
            return
        n = int(e.stream_changes) - before[0]
        if n <= 0:
            return
        dx = int(e.x_changes) - before[1]
        start = int(e.segment_start)
        why = "X no longer fits them: the camera moved?" if dx == n else \
            "X still fits them: the target or the base frame moved?" if dx == 0 else \
            f"X no longer fits the samples after {dx} of them"
        what = "the stream changed" if n == 1 else f"the stream changed {n} times, the last"
        self._change_said(
            f"{what}: the {lib.AXXB_WATCH_CAP} samples the gate rejected last (from sample "
            f"{start} on) agree with one another, not with the samples before ({why}); "
            "calibrating again from them, no estimate until they make one", start, dx > 0)

    def _change_said(self, text: str, segment_start: int, x_changed: bool) -> None:
        # calibrate_file says it at the line instead, as the CLI (an instance attribute)
        warn_at_caller(ChangeWarning(text, segment_start, x_changed))

    def _pushed(self, first: int, n: int, ts: Union[Sequence[float], np.ndarray, None],
                est_sample: int) -> None:
        """Samples first .. first + n - 1 went in, with time stamps ts[:n] (or none), and
        the estimate is now est_sample's: keep the last one's t, and the estimate's."""
        if n == 0:
            return

        def t_of(i: int) -> Optional[float]:
            return None if ts is None else float(ts[i])

        self._push_t = (first + n - 1, t_of(n - 1))
        if first <= est_sample < first + n:
            self._est_t = (est_sample, t_of(est_sample - first))

    def _current(self) -> Any:
        """The C library's current estimate (axxb_estimate_get into self._est)."""
        lib.axxb_estimate_get(self._c, self._est)
        return self._est[0]

    def _time_of(self, sample: int) -> Optional[float]:
        for index, t in (self._est_t, self._push_t):
            if index == sample and sample > 0:
                return t
        return None

    def _check_sample(self, T_base_gripper: Any, T_camera_target: Any,
                      t: Any = None) -> Tuple[np.ndarray, np.ndarray, Optional[float]]:
        """(a, b, t) as push hands them to C, after every check axxb_push makes;
        InvalidInputError naming the argument at fault. Changes nothing: calibrate_file
        asks it before the calibrator (and so the mount) is made."""
        t_value = _time(t)  # first, as the CLI checks a line's t before its poses
        # In the library's order: the first pose fully (finite in Python, rigid in C),
        # then the second; so the error named is the one axxb_push and the CLI name.
        tol = self._cfg.orthonormal_tol
        return _rigid("T_base_gripper", T_base_gripper, tol), \
            _rigid("T_camera_target", T_camera_target, tol), t_value

    def _refused(self) -> None:
        self._last = None
        self._invalid += 1
        # refused here rather than by axxb_push: the chain of motions breaks the same
        lib.axxb_chain_break(self._c)

    def push_many(self, T_base_gripper: Any, T_camera_target: Any,
                  t: Optional[ArrayLike] = None) -> Optional[Estimate]:
        """Push N samples at once, in order: arrays of shape (N, 4, 4) (and t, if given,
        of N finite time stamps). Exactly the same as N calls of push(), in one C loop.

        Returns the estimate of the last calibration made in this batch, or None when the
        batch made none. Arrays are checked whole before anything is pushed (shape, dtype,
        NaN/Inf, and t: InvalidInputError naming the index). A sample the C library
        rejects (not rigid, not orthonormal, ...) raises InvalidInputError with .index
        set: the samples before it have been pushed, it and the ones after it have not.
        """
        try:
            a = as_poses("T_base_gripper", T_base_gripper)
            n = a.shape[0]
            b = as_poses("T_camera_target", T_camera_target, n)
            ts = _times(t, n)
        except InvalidInputError:
            self._refused()  # these samples are lost to a chain of motions
            raise
        first = self.samples + 1
        before = self._changes()
        last_cal = ffi.new("int64_t *")
        cal_est = ffi.new("axxb_estimate *")
        err = ffi.new("axxb_status *")
        counts = ffi.new("uint64_t[]", lib.AXXB_OUTCOME_COUNT)
        done = lib.axxbpy_push_many(self._c, ffi.from_buffer("double[]", a),
                                    ffi.from_buffer("double[]", b), n, self._result,
                                    last_cal, cal_est, counts, err)
        for i in range(lib.AXXB_OUTCOME_COUNT):
            self._counts[i] += counts[i]
        if done > 0:
            self._last = _push_result(self._result)
        # before a raise too: the samples before a bad one went in, with their t
        now = self._current()
        self._pushed(first, int(done), ts, int(now.sample))
        self._say_changes(before, now)
        if err[0] != lib.AXXB_OK:
            self._last = None
            self._invalid += 1
            pa = ffi.from_buffer("axxb_tf[]", a)
            pb = ffi.from_buffer("axxb_tf[]", b)
            raise self._push_error(err[0], pa + done, pb + done, int(done))
        if last_cal[0] < 0:
            return None
        # what push() returned for that sample, which later ones may have changed since
        return self._estimate_from(cal_est[0], t=None if ts is None else float(ts[last_cal[0]]))

    def _push_error(self, status: int, pa: Any, pb: Any, index: Optional[int]) -> Exception:
        # axxb_push does not say which matrix was at fault; the first one that fails
        # axxb_tf_check with the same tolerance is the one.
        tol = self._cfg.orthonormal_tol
        arg = "T_base_gripper" if lib.axxb_tf_check(pa, tol) != lib.AXXB_OK else "T_camera_target"
        bad = _tf_to_array(pa[0] if arg == "T_base_gripper" else pb[0])
        hint = orthonormal_hint(bad[:3, :3], tol) if status == lib.AXXB_ERR_NOT_ORTHONORMAL \
            else None
        return from_status(status, argument=arg, index=index, detail=hint)

    # ---- reading ---------------------------------------------------------------------
    def _status(self) -> str:
        return status_name(lib.axxb_estimate_get(self._c, self._est))


    def _refine_batch(self, A: np.ndarray, B: np.ndarray) -> Estimate:
        """The current estimate refined over the whole recording (A, B: the samples
        pushed, (N, 4, 4) float64), or as it is with the fit's status when that fails."""
        e = ffi.new("axxb_estimate *")
        lib.axxb_estimate_get(self._c, e)
        info = ffi.new("axxb_batch_info *")
        A = np.ascontiguousarray(A, dtype=np.float64)
        B = np.ascontiguousarray(B, dtype=np.float64)
        status = lib.axxb_refine_batch(e, self._cfg.mount,
                                       ffi.cast("axxb_tf *", ffi.from_buffer(A)),
                                       ffi.cast("axxb_tf *", ffi.from_buffer(B)), len(A), info)
        est = self._estimate_from(e[0])
        if status != lib.AXXB_OK:
            return replace(est, batch=BatchFit(
                status=status_name(status), samples_used=int(info.samples_used),
                samples_rejected=int(info.samples_rejected),
                samples_repeated=int(info.samples_repeated), iterations=int(info.iterations)))
        return replace(est, batch=BatchFit(
            status="ok", robot_rot_deg=math.degrees(info.robot_rot_rad),
            camera_rot_deg=math.degrees(info.camera_rot_rad), trans_m=float(info.trans_m),
            samples_used=int(info.samples_used), samples_rejected=int(info.samples_rejected),
            samples_repeated=int(info.samples_repeated), iterations=int(info.iterations)))

    def _estimate_from(self, e: Any, t: Optional[float] = None) -> Estimate:
        """An Estimate of the C estimate e; t: its sample's time stamp, when that is not
        one the calibrator keeps (_time_of)."""
        ok = e.status == lib.AXXB_OK
        sample = int(e.sample)
        return Estimate(
            X=_tf_to_array(e.X),
            status=status_name(e.status),
            sample=sample,
            calibrations=int(e.calibrations),
            residual_rot_rad=float(e.residual_rot_rad),
            residual_trans_m=float(e.residual_trans_m),
            pair_conditioning=float(e.pair_conditioning),
            mount=self.mount,
            mode=self.mode,
            t=self._time_of(sample) if t is None else t,
            unobservable_axis=_unobservable_axis(e),
            contradiction=_CONTRADICTIONS.get(int(e.contradiction))
            if e.status == lib.AXXB_ERR_INCONSISTENT else None,
            **self._uncertainty(e, ok),
        )

    def _uncertainty(self, e: Any, ok: bool) -> Dict[str, Any]:
        d: Dict[str, Any] = {}
        if self._settings["unknown_scale"]:
            d.update(scale=float(e.scale), scale_sigma=_known(float(e.sigma_scale)))
        if self._settings["camera_input"] == "motions":
            d.update(chain_restarts=int(e.chain_restarts))
        if self.mode != "fused":
            return d
        d.update(
            consistency_rot_deg=math.degrees(e.consistency_rot_rad),
            consistency_trans_m=float(e.consistency_trans_m),
            samples_accepted=int(e.samples_accepted),
            rejected_screw=int(e.rejected_screw),
            rejected_residual=int(e.rejected_residual),
            keyframes_evicted=int(e.keyframes_evicted),
            pending_dropped=int(e.pending_dropped),
            stats_restarts=int(e.stats_restarts))
        if self._settings["camera_input"] == "poses":
            d.update(stream_changes=int(e.stream_changes), x_changes=int(e.x_changes),
                     segment_start=int(e.segment_start))
        if ok:
            cov = np.array([[e.cov[i][j] for j in range(6)] for i in range(6)])
            d.update(covariance=cov if np.isfinite(cov).all() else None,
                     sigma_rot_deg=_known(math.degrees(e.sigma_rot_rad)),
                     sigma_trans_m=_known(float(e.sigma_trans_m)))
        return d

    @property
    def estimate(self) -> Estimate:
        """The current estimate (status "too_few_motions" until a calibration is made).
        In fused mode it lags the samples pushed by at most 5% of them or 64 (the solve
        is deferred, axxb_refresh); refresh() brings it up to date."""
        return self._estimate_from(self._current())

    def refresh(self) -> Estimate:
        """Fused mode: solve the statistics now if samples entered them since the last
        solve (axxb_refresh), and return the estimate; the batch functions (calibrate,
        calibrate_file, calibrate_hand_eye) end with it. Other modes: the estimate."""
        status = lib.axxb_refresh(self._c)
        if status == lib.AXXB_ERR_SOLVER:
            raise from_status(status)
        e = self._current()
        if e.sample == self._push_t[0]:  # solved now, at the last sample pushed
            self._est_t = self._push_t
        return self._estimate_from(e)

    @property
    def last_result(self) -> Optional[PushResult]:
        """What the last push did, or None before any push, after reset(), and after a
        push that raised (bad data)."""
        return self._last

    @property
    def last_outcome(self) -> Optional[str]:
        """last_result.outcome (axxb_outcome_name), or None as for last_result."""
        return None if self._last is None else self._last.outcome

    @property
    def samples(self) -> int:
        """Valid samples pushed since init/reset."""
        return sum(self._counts)

    @property
    def outcome_counts(self) -> Dict[str, int]:
        """How many valid samples had each outcome since init/reset, plus "invalid": the
        push() and push_many() calls that raised InvalidInputError."""
        d = dict(zip(_OUTCOMES, self._counts))
        d["invalid"] = self._invalid
        return d

    def chain_break(self) -> None:
        """camera_input="motions": a sample was lost before it reached the calibrator
        (a line that did not parse, a frame the odometry dropped), so the next camera
        motion does not start at the last sample pushed; the next sample starts a new
        chain, as after a refused push (axxb_chain_break). No effect with poses."""
        lib.axxb_chain_break(self._c)

    def reset(self) -> None:
        """Forget every sample and estimate; keep the configuration."""
        lib.axxb_reset(self._c)
        self._clear_python_state()


#: What a Calibrator itself keeps (the C state, unpicklable, and its Python mirror), read
#: from one: every other attribute is a subclass's, copied and pickled as it is.
_CALIBRATOR_ATTRIBUTES = frozenset(vars(Calibrator()))


def _known(sigma: float) -> Optional[float]:
    """A sigma, or None where C's is infinite: an X fitted exactly (three samples, the
    gate off) leaves no residual to measure the noise by, and the CLI's JSON says null."""
    return sigma if math.isfinite(sigma) else None


def _time(t: Any) -> Optional[float]:
    """A time stamp as push keeps it: None, or a finite real number. A string is refused
    rather than parsed, and a non-finite t as the CLI refuses its line."""
    if isinstance(t, np.ndarray) and t.shape == () and t.dtype.kind in "iuf":
        t = t.item()
    if t is None:
        return None
    value = real_scalar(t)
    if value is None:
        raise InvalidInputError(f"t={t!r}: expected a real number (the time stamp) or None",
                                argument="t")
    if not math.isfinite(value):
        raise InvalidInputError(f"t={t!r}: time t is not finite", code=lib.AXXB_ERR_NONFINITE,
                                argument="t")
    return value


def _times(t: Any, n: int) -> Optional[np.ndarray]:
    """N time stamps for push_many, as _time checks one, or None."""
    if t is None:
        return None
    ts = as_real_array("t", t, batch=True)
    if ts.shape != (n,):
        raise InvalidInputError(f"t: expected {n} time stamps, got shape {ts.shape}",
                                argument="t")
    bad = np.flatnonzero(~np.isfinite(ts))
    if bad.size:
        i = int(bad[0])
        raise InvalidInputError(f"t[{i}]={float(ts[i])!r}: time t is not finite",
                                code=lib.AXXB_ERR_NONFINITE, argument="t", index=i)
    return ts


def _rigid(name: str, T: Any, orthonormal_tol: float) -> np.ndarray:
    """T checked as axxb_push checks a pose (finite here, axxb_tf_check in C)."""
    a = as_pose(name, T)
    status = lib.axxb_tf_check(ffi.from_buffer("axxb_tf *", a), orthonormal_tol)
    if status != lib.AXXB_OK:
        hint = orthonormal_hint(a[:3, :3], orthonormal_tol) \
            if status == lib.AXXB_ERR_NOT_ORTHONORMAL else None
        raise from_status(status, argument=name, detail=hint)
    return a


def _c_layout() -> Tuple[int, str, int]:
    """What the bytes of an axxb_calib mean in this build: a pickled calibrator is
    restored only into the same (sizeof(axxb_calib), version, AXXB_RING_CAP)."""
    version = f"{lib.AXXB_VERSION_MAJOR}.{lib.AXXB_VERSION_MINOR}.{lib.AXXB_VERSION_PATCH}"
    return (ffi.sizeof("axxb_calib"), version, int(lib.AXXB_RING_CAP))


def _fresh_calib() -> Any:
    """An axxb_calib just initialised with the defaults (its first bytes are the magic)."""
    cfg = ffi.new("axxb_config *")
    lib.axxb_config_default(cfg)
    c = ffi.new("axxb_calib *")
    lib.axxb_init(c, cfg)
    return c


def _unobservable_axis(e: Any) -> Optional[np.ndarray]:
    # the C field is 0 for every other status: None says "does not apply" instead
    if e.status not in (lib.AXXB_ERR_PARALLEL_AXES, lib.AXXB_ERR_NO_AXIS_TRANSLATION):
        return None
    return np.array([float(v) for v in e.unobservable_axis])


def _push_result(r: Any) -> PushResult:
    return PushResult(
        sample=int(r.sample),
        outcome=_outcome_name(r.outcome),
        search_restarted=bool(r.search_restarted),
        calibrated=bool(r.calibrated),
        solve_status=status_name(r.solve_status),
        rotation_rad=float(r.rotation_rad),
        translation_m=float(r.translation_m),
        axis_angle_rad=float(r.axis_angle_rad),
    )


def check_keywords(function: str, config: Mapping[str, Any]) -> None:
    """TypeError, in function's name, for a keyword that is no Calibrator keyword: the
    batch functions pass theirs on, and Python's own message would name
    Calibrator.__init__ instead."""
    unknown = [k for k in config if k not in _DEFAULTS]
    if unknown:
        raise TypeError(f"{function}() got an unexpected keyword argument {unknown[0]!r} "
                        f"(axxb's keywords: {', '.join(_DEFAULTS)})")


def _batch_model_applies(settings: Mapping[str, Any]) -> bool:
    """Whether axxb_refine_batch's model is that of a calibrator of these settings (all
    keywords): fused mode, metric camera poses."""
    return (settings["mode"] == "fused" and not settings["unknown_scale"]
            and settings["camera_input"] == "poses")


def batch_refine_wanted(batch_refine: Optional[bool], config: Mapping[str, Any]) -> bool:
    """Whether a batch function refines, for its batch_refine and config (the keywords
    given): None, where the model applies; True, there, and a ConfigError elsewhere (as
    build/axxb --batch refuses it: asked for, it must not be left out without a word);
    False, never."""
    if batch_refine is not None and not isinstance(batch_refine, (bool, np.bool_)):
        raise ConfigError(f"batch_refine={batch_refine!r}: expected True, False or None",
                          argument="batch_refine")
    applies = _batch_model_applies({**_DEFAULTS, **config})
    if batch_refine and not applies:
        raise ConfigError("batch_refine=True refines the fused mode's estimate of camera "
                          "poses at a known scale", argument="batch_refine")
    return applies if batch_refine is None else bool(batch_refine)


def calibrate(T_base_gripper: Any, T_camera_target: Any, *,
              t: Optional[ArrayLike] = None, batch_refine: Optional[bool] = None,
              **config: Any) -> Estimate:
    """Calibrate from a whole recording: T_base_gripper and T_camera_target of shape
    (N, 4, 4), t (optional) N finite time stamps; config: the keywords of Calibrator
    (mount, mode, alpha_deg, ...).

    Returns the final estimate of the stream (the one a Calibrator fed the same samples
    would hold at the end), and, in fused mode with known scale and camera poses, that
    estimate refined by maximum likelihood over the whole recording (axxb_refine_batch:
    every sample weighed by its own lever, the noise measured with X; samples the fit
    finds beyond the noise left out), with what it measured in est.batch.
    batch_refine: None (the default) refines where that model applies; False gives the
    online estimate alone, as a Calibrator or the CLI ends with it; True asks for the
    refinement (a ConfigError where it does not apply). When the data do not determine all of X its
    status says why (e.g. "too_few_motions", X the identity placeholder;
    "parallel_axes", X the part that is determined: see Estimate): check est.ok.

    Bad samples are not skipped: any invalid pose raises InvalidInputError naming the
    argument and index (a batch with bad poses in it is most likely a bug upstream; to
    skip them, push them one by one with a Calibrator and catch the error).
    """
    check_keywords("calibrate", config)
    refine = batch_refine_wanted(batch_refine, config)
    c = Calibrator(**config)
    a = as_poses("T_base_gripper", T_base_gripper)  # once: push_many takes it as it is
    b = as_poses("T_camera_target", T_camera_target)
    c.push_many(a, b, t=t)
    est = c.refresh()
    if refine and est.ok:
        since = (est.segment_start or 1) - 1  # one X and one Y: since the last change
        est = c._refine_batch(a[since:], b[since:])
    if len(a):
        warn_if_units_look_wrong(est, c.config, position_span(a))
    return est


def position_span(T: np.ndarray) -> float:
    """The largest extent along x, y or z of the positions of the poses T (N, 4, 4), the
    length unit_hint weighs against max_translation; 0 for no poses."""
    return float(np.ptp(T[:, :3, 3], axis=0).max()) if len(T) else 0.0


def unit_hint(est: Estimate, config: Mapping[str, Any], span: float) -> Optional[str]:
    """The CLI's unit hint (tools/axxb.c unit_hint), in its words, when a batch ends
    without an estimate and the robot's positions span over 10x max_translation (every
    motion refused by its length, as poses in millimetres with d in metres make it)."""
    d = float(config["max_translation"])
    if est.ok or config["mode"] == "traditional" or not span > 10.0 * d:
        return None
    return (f"the robot's positions span {span:g} (in the poses' unit), and motions longer "
            f"than max_translation={d:g} are not used: if the poses are in millimetres, pass "
            f"max_translation={d * 1000.0:g}")


def warn_if_units_look_wrong(est: Estimate, config: Mapping[str, Any], span: float) -> None:
    """A UnitWarning of unit_hint, or when inconsistent with no X that fits the
    translations: the CLI's hints (tools/axxb.c, unit_hint and scale_hint), in its
    words."""
    if est.contradiction == "translations":
        warn_at_caller(UnitWarning(
            "no X fits these poses: if the camera's translations are in another unit than "
            "the robot's (millimetres against metres), unknown_scale=True fits it; else "
            "check the mount and that no pose is inverted"))
    hint = unit_hint(est, config, span)
    if hint is not None:
        warn_at_caller(UnitWarning(hint))
