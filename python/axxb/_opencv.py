"""calibrate_hand_eye: cv2.calibrateHandEye's arguments and return values, axxb's solver.

Switching is one line:

    R, t = cv2.calibrateHandEye(R_gripper2base, t_gripper2base, R_target2cam, t_target2cam)
    R, t = axxb.calibrate_hand_eye(R_gripper2base, t_gripper2base, R_target2cam, t_target2cam)
"""
from __future__ import annotations

import math
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from ._arrays import as_real_array, check_finite
from ._axxb import ffi, lib
from ._core import (DEFAULTS, MODES, Estimate, calibrate, check_keywords, position_span,
                    unit_hint)
from ._errors import (DegenerateError, Error, InvalidInputError, from_status, orthonormal_hint,
                      status_code, strerror)

__all__ = ["calibrate_hand_eye"]


#: The shapes a 3-vector (a rotation vector, a translation) may have, as OpenCV's.
_VECTOR_SHAPES = ((3,), (3, 1), (1, 3))


def _items(name: str, seq: Any) -> List[np.ndarray]:
    """The elements of a list whose elements differ in shape, each as a float64 array
    (InvalidInputError naming the argument and the index of one that is no numbers)."""
    try:
        elements = iter(seq)
    except TypeError:  # not a sequence at all: say what it is
        as_real_array(name, seq)
        raise InvalidInputError(f"{name}: expected a list of arrays, got "
                                f"{type(seq).__name__}", argument=name) from None
    items = []
    for i, item in enumerate(elements):
        try:
            items.append(as_real_array(f"{name}[{i}]", item))
        except InvalidInputError as e:
            raise InvalidInputError(str(e), argument=name, index=i) from None
    return items


def _rvec_poses(name: str, rvecs: np.ndarray, t: np.ndarray,
                index_of: Optional[List[int]] = None) -> np.ndarray:
    """(k, 4, 4) transforms of (k, 3) finite rotation vectors and translations, by the C
    library's Rodrigues. InvalidInputError for a rotation vector it refuses (longer than
    AXXB_MAX_ROTATION_VECTOR), named name[index_of[i]] (name[i] without index_of)."""
    n = rvecs.shape[0]
    T = np.zeros((n, 4, 4))
    err = ffi.new("axxb_status *")
    done = int(lib.axxbpy_tf_from_rvec_many(
        ffi.from_buffer("double[]", T, require_writable=True),
        ffi.from_buffer("double[]", np.ascontiguousarray(t)),
        ffi.from_buffer("double[]", np.ascontiguousarray(rvecs)), n, err))
    if err[0] != lib.AXXB_OK:
        detail = f"its length is {float(np.linalg.norm(rvecs[done])):g} rad" \
            if err[0] == lib.AXXB_ERR_LONG_ROTATION_VECTOR else None
        raise from_status(err[0], argument=name,
                          index=done if index_of is None else index_of[done], detail=detail)
    return T


def _rotations(name: str, R: Any) -> Tuple[np.ndarray, bool]:
    """(array, is_rvec): (N, 3, 3) matrices or (N, 3) rotation vectors. A list may mix
    the vector shapes (3, 3x1, 1x3), and vectors with matrices, as cv2 accepts: each
    element is a 3x3 matrix or has 3 elements, never both."""
    try:
        arr = np.asarray(R)
        regular = arr.dtype.kind in "iuf"
    except (ValueError, TypeError):
        regular = False
    if regular:
        # R itself: a list's bools are floats in arr, and the check must see them
        arr = as_real_array(name, R, batch=True)
        if arr.shape == (0,):  # an empty list: no poses (DegenerateError, as for arrays)
            return np.zeros((0, 3, 3)), False
        if arr.ndim == 3 and arr.shape[1:] == (3, 3):
            return arr, False
        if arr.ndim == 3 and arr.shape[1:] in ((3, 1), (1, 3)):
            return np.ascontiguousarray(arr.reshape(-1, 3)), True
        if arr.ndim == 2 and arr.shape[1] == 3:
            return arr, True
        raise InvalidInputError(
            f"{name}: expected a list of 3x3 rotation matrices or of 3-vector rotation "
            f"vectors, got an array of shape {arr.shape}", argument=name)
    # A list of differently shaped items: take them one by one.
    items = _items(name, R)
    for i, a in enumerate(items):
        if a.shape != (3, 3) and a.shape not in _VECTOR_SHAPES:
            raise InvalidInputError(
                f"{name}[{i}]: expected a 3x3 rotation matrix or a rotation vector (3, 3x1 "
                f"or 1x3), got shape {a.shape}", argument=name, index=i)
    vec_at = [i for i, a in enumerate(items) if a.shape != (3, 3)]
    if len(vec_at) == len(items):
        return np.ascontiguousarray(np.stack([a.reshape(3) for a in items])), True
    out = np.stack([a if a.shape == (3, 3) else np.eye(3) for a in items])
    if vec_at:  # matrices and vectors: the vectors become matrices
        rvecs = np.ascontiguousarray(np.stack([items[i].reshape(3) for i in vec_at]))
        for j, i in enumerate(vec_at):
            if not np.isfinite(rvecs[j]).all():
                bad = int(np.flatnonzero(~np.isfinite(rvecs[j]))[0])
                raise from_status(lib.AXXB_ERR_NONFINITE, argument=name, index=i,
                                  detail=f"entry [{bad}] is {rvecs[j][bad]}")
        out[vec_at] = _rvec_poses(name, rvecs, np.zeros_like(rvecs), vec_at)[:, :3, :3]
    return np.ascontiguousarray(out), False


def _translations(name: str, t: Any) -> np.ndarray:
    try:
        arr = as_real_array(name, t)
    except InvalidInputError:  # differently shaped items, or no numbers: one by one
        items = _items(name, t)
        for i, a in enumerate(items):
            if a.shape not in _VECTOR_SHAPES:
                raise InvalidInputError(f"{name}[{i}]: expected a 3-vector (3, 3x1 or 1x3), "
                                        f"got shape {a.shape}", argument=name, index=i)
        arr = np.stack([a.reshape(3) for a in items]) if items else np.zeros((0, 3))
    if arr.shape == (0,):  # an empty list: no poses
        arr = arr.reshape(0, 3)
    if arr.ndim == 3 and arr.shape[1:] in ((3, 1), (1, 3)):
        arr = arr.reshape(-1, 3)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InvalidInputError(f"{name}: expected a list of 3-vectors (3, 3x1 or 1x3), got "
                                f"an array of shape {arr.shape}", argument=name)
    return np.ascontiguousarray(arr)


def _check_counts(name: str, n: int, what: str, other_name: str, m: int, other_what: str) -> None:
    """InvalidInputError unless n == m. The shorter list is blamed: a pose missing from
    one list is likelier than one too many in the other."""
    if n == m:
        return
    if n > m:
        name, n, what, other_name, m, other_what = other_name, m, other_what, name, n, what
    raise InvalidInputError(f"{name}: {n} {what} for {m} {other_what} in {other_name}",
                            argument=name)


def _poses(R_name: str, R: Any, t_name: str, t: Any) -> np.ndarray:
    """(N, 4, 4) transforms from OpenCV-style rotations and translations."""
    rot, is_rvec = _rotations(R_name, R)
    n = rot.shape[0]
    tr = _translations(t_name, t)
    _check_counts(R_name, n, "rotations", t_name, tr.shape[0], "translations")
    check_finite(R_name, rot, batch=True)
    check_finite(t_name, tr, batch=True)
    if is_rvec:
        return _rvec_poses(R_name, rot, tr)
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = rot
    T[:, :3, 3] = tr
    T[:, 3, 3] = 1.0
    return T


def _rigid_inverse(T: np.ndarray) -> np.ndarray:
    out = np.zeros_like(T)
    Rt = np.transpose(T[:, :3, :3], (0, 2, 1))
    out[:, :3, :3] = Rt
    out[:, :3, 3] = -np.einsum("nij,nj->ni", Rt, T[:, :3, 3])
    out[:, 3, 3] = 1.0
    return out


#: axxb's name of each pose -> the cv2 arguments it was made from (rotation, translation).
_CV2_NAMES = {
    "T_base_gripper": ("R_gripper2base", "t_gripper2base"),
    "T_camera_target": ("R_target2cam", "t_target2cam"),
}

_TRANSLATION_FAULTS = (lib.AXXB_ERR_NONFINITE, lib.AXXB_ERR_TOO_LARGE)

#: What to try, by the status of a DegenerateError (the rest: _SELECTION_HINT).
_HINTS = {
    "parallel_axes": "every rotation is about one axis, {axis}: rotate about at least two "
                     "different axes",
    "no_axis_translation": "every rotation is about one axis, {axis} (planar motion): X is "
                           "known but for its translation along it; tilt the tool about "
                           "another axis to get it",
    "no_rotation": "the robot only translates between the poses: rotate it too",
    "no_motion": "the poses hardly move: rotate and translate the robot between them",
    "no_scale": "with unknown_scale=True the camera must translate, not only turn about its "
                "centre",
}
#: inconsistent, by Estimate.contradiction: which poses contradict AX = XB.
_CONTRADICTION_HINTS = {
    "rotations": "no X fits the rotations: for a camera fixed beside the robot pass "
                 "base2gripper (the inverse robot poses) where gripper2base goes, as OpenCV "
                 "documents (mount= does not change what is passed); else check that no "
                 "transform is inverted",
    "translations": "the rotations fit and the translations do not: check that "
                    "t_target2cam and t_gripper2base are in one unit (metres both, or pass "
                    "unknown_scale=True), and, every rotation being about one axis, the "
                    "mount",
    "outliers": "the outlier gate rejected {rejected} of the poses and accepted "
                "{accepted}: mostly outliers, or the wrong mount or a transform inverted, "
                "against which a few neighbouring poses agree",
}
_GATE_HINT = ("the outlier gate judged none of the poses (it judges them against each other "
              "from about 6 on, by their motions of gate_beta_deg or more) and uses none it "
              "could not judge: add poses, or pass gate_sigmas=0 to use them untested")
_NO_TURN_HINT = ("no two robot poses differ by gate_beta_deg ({beta:g} deg) of rotation or "
                 "more, so no motion is one the outlier gate tests, and pure translations "
                 "are judged only once its ring of {ring} is full (then no_rotation): "
                 "rotate the robot between poses, or pass gate_sigmas=0 to use them untested")
_SELECTION_HINT = ("too few poses, or no motion pair passing the selection rules; try more "
                   "varied rotations, smaller alpha_deg/beta_deg, or mode='traditional'")
_FUSED_FEW_HINT = ("the outlier gate accepted {accepted} of the poses, too few to fix X: add "
                   "poses with more varied rotations (motions of gate_beta_deg, {beta:g} deg, "
                   "or more are the ones it tests), or pass gate_sigmas=0 to use them untested")


def _user_names(e: InvalidInputError, poses: Dict[str, np.ndarray],
                orthonormal_tol: float) -> Error:
    """e (raised by calibrate on the poses made here, by name) in the names of the cv2
    arguments: a translation too large blames the t_ argument (so does a non-finite
    entry: after the check of the inputs, only the inverted translation of eye-to-hand
    overflowing), the checks of the rotation block the R_ argument."""
    if e.argument not in _CV2_NAMES or e.code is None:
        return e
    R_name, t_name = _CV2_NAMES[e.argument]
    name = t_name if e.code in _TRANSLATION_FAULTS else R_name
    hint = None
    if e.code == lib.AXXB_ERR_NOT_ORTHONORMAL and e.index is not None:
        hint = orthonormal_hint(poses[e.argument][e.index, :3, :3], orthonormal_tol)
    return from_status(e.code, argument=name, index=e.index, detail=hint)


def _repeats(T_bg: np.ndarray, T_ct: np.ndarray) -> int:
    """Poses that repeat the one before, both of them bit for bit (outcome "repeat")."""
    same = np.all(T_bg[1:] == T_bg[:-1], axis=(1, 2)) & np.all(T_ct[1:] == T_ct[:-1], axis=(1, 2))
    return int(same.sum())


#: Poses up to which _largest_turn_deg compares all pairs (N^2 / 2 traces).
_ALL_PAIRS_MAX = 256


def _largest_turn_deg(T_bg: np.ndarray) -> float:
    """The largest rotation between two of the robot poses, degrees: over all pairs up to
    _ALL_PAIRS_MAX poses; beyond, from each pose to the first and the last (O(N); at
    least half the largest, by the triangle inequality, and the hint it serves is about
    poses that do not turn at all)."""
    if len(T_bg) < 2:
        return 0.0
    R = T_bg[:, :3, :3].reshape(len(T_bg), 9)
    # trace(R_i^T R_j) is the dot product of the flattened matrices
    traces = R @ R.T if len(R) <= _ALL_PAIRS_MAX else R @ R[[0, -1]].T
    return math.degrees(math.acos(max(-1.0, min(1.0, (float(traces.min()) - 1.0) / 2.0))))


def _degenerate(est: Estimate, n: int, config: Dict[str, Any], span: float, repeats: int = 0,
                no_turn: bool = False) -> DegenerateError:
    """config: the Calibrator's; span: the largest extent of the robot's positions;
    no_turn: no two robot poses turn by gate_beta_deg."""
    code = status_code(est.status)
    unit = unit_hint(est, config, span)
    if n < 3:
        hint = "at least three poses are needed"
    elif unit is not None:  # every motion refused by its length: the cause, said first
        hint = unit
    elif est.status == "too_few_motions" and est.mode == "fused" and n - repeats < 3:
        hint = (f"{repeats} of the {n} poses repeat the one before, bit for bit: the robot "
                "and the camera did not move between them")
    elif est.status == "too_few_motions" and est.mode == "fused" and not est.samples_accepted \
            and no_turn:
        hint = _NO_TURN_HINT.format(beta=config["gate_beta_deg"], ring=int(lib.AXXB_RING_CAP))
    elif est.status == "too_few_motions" and est.mode == "fused" and not est.samples_accepted:
        hint = _GATE_HINT
    elif est.status == "too_few_motions" and est.mode == "fused":
        hint = _FUSED_FEW_HINT.format(accepted=est.samples_accepted, beta=config["gate_beta_deg"])
    elif est.status == "inconsistent":
        # only a fused solve is inconsistent (axxb.h, axxb_contradiction), and a fused
        # Estimate has the gate's counts and, inconsistent, the contradiction
        assert est.contradiction is not None and est.rejected_screw is not None \
            and est.rejected_residual is not None
        hint = _CONTRADICTION_HINTS[est.contradiction].format(
            rejected=est.rejected_screw + est.rejected_residual, accepted=est.samples_accepted)
    else:
        axis = "" if est.unobservable_axis is None else \
            "({:.6f} {:.6f} {:.6f})".format(*est.unobservable_axis)
        hint = _HINTS.get(est.status, _SELECTION_HINT).format(axis=axis)
    return DegenerateError(f"{strerror(code)}: no estimate from {n} poses with mode="
                           f"{est.mode!r}, status {est.status} ({hint})", code=code)


def calibrate_hand_eye(
    R_gripper2base: ArrayLike,
    t_gripper2base: ArrayLike,
    R_target2cam: ArrayLike,
    t_target2cam: ArrayLike,
    *opencv_args: Any,
    method: Optional[int] = None,
    batch_refine: Optional[bool] = None,
    **config: Any,
) -> Tuple[np.ndarray, np.ndarray]:
    """Drop-in for cv2.calibrateHandEye: same arguments, same return values.

    R_gripper2base, R_target2cam: lists (or arrays) of 3x3 rotation matrices, or of
    rotation vectors (3, 3x1 or 1x3; Rodrigues, as OpenCV's rvec), or a list mixing
    them, as cv2 accepts. t_gripper2base, t_target2cam: lists of translations (3, 3x1
    or 1x3). Every entry is a real number (strings are refused, not parsed). Returns
    (R_cam2gripper 3x3, t_cam2gripper 3x1), float64.

    Eye-to-hand works as in OpenCV: pass base2gripper (the inverse robot poses) where
    gripper2base is expected, and the result is cam2base, the camera in the robot base.
    In axxb's terms that is mount="eye-to-hand" with T_base_gripper the inverse of what
    was passed; you may say mount="eye-to-hand" here, with the same (OpenCV) inputs, and
    get the same cam2base: the mount changes only which frames the arguments are read in,
    not what you pass. The same to rounding on exact data, and for the online estimate;
    the batch refinement (from 50 poses) models each pose's noise in the mount's frames,
    so with noise the two differ within their sigmas (0.06 mm on one of five noisy
    60-pose recordings): pass mount="eye-to-hand" for a fixed camera's model.

    The estimate is calibrate's: the fused online run, refined by maximum likelihood
    over every pose (batch_refine as for calibrate; False: the online estimate alone)
    since the last change of the recording, if the change watch called one (the camera
    moved on the gripper, or the target moved: a ChangeWarning says from which pose on;
    the poses before it are then in no part of X).

    config: the keywords of axxb.Calibrator (mode, alpha_deg, beta_deg, ...). There is no
    OpenCV method: passing it, as method= or as a fifth positional argument, raises
    TypeError.

    Raises InvalidInputError (a ValueError) for bad input, naming the argument as passed
    here (R_gripper2base, t_gripper2base, R_target2cam, t_target2cam) and the index, in
    the message and in .argument and .index. Raises DegenerateError, with .status saying
    why, when the data determine no estimate, rather than returning an arbitrary matrix
    as OpenCV may. That is the fused mode's promise: paper and traditional, the seed's
    methods, solve each calibration from the latest pair of motions their rules pass
    and test nothing else, so the wrong mount, or motions too small for a pair to fix
    X (a camera-rate stream of 1-degree steps in traditional mode), give a matrix with
    status ok; they are there to reproduce the paper.

    - too_few_motions: fewer than three poses; in the default mode (fused) also 3 to 5
      exact poses, because its outlier gate judges poses against each other from about 6
      on and uses none it could not judge (gate_sigmas=0 switches the gate off and
      calibrates from 3 poses); in paper and traditional mode, no pair of motions passing
      the selection rules and the degeneracy test;
    - no_axis_translation, parallel_axes: every rotation is about one axis (fused mode);
      the first when the translations fix all of X but its translation along the axis;
    - no_rotation: pure translations, once the gate's ring of 32 is full (from about 36
      poses; fewer are too_few_motions, and the message says that no two poses turn by
      gate_beta_deg);
      no_motion: no rotation and hardly any translation (fused mode);
    - no_scale: with unknown_scale=True, camera translations that do not fix the scale;
    - inconsistent: poses that contradict AX = XB, usually the wrong mount, an inverted
      transform, or camera and robot translations in different units (fused mode); the
      message says which poses contradict it (rotations, translations, or the gate's
      counts).
    """
    if opencv_args or method is not None:
        given = "a fifth positional argument" if opencv_args else "method="
        raise TypeError(
            f"axxb.calibrate_hand_eye takes no OpenCV method argument (got {given}): drop "
            "it; axxb's solver is chosen with mode= (" + ", ".join(repr(m) for m in MODES)
            + ")")
    # cv2's output arguments, as a cv2 call may name them: None is what they mean there
    for out in ("R_cam2gripper", "t_cam2gripper"):
        if config.get(out, None) is not None:
            raise TypeError(f"axxb.calibrate_hand_eye: {out}= would be an array for cv2 to "
                            "fill; axxb returns new arrays: drop it")
        config.pop(out, None)
    check_keywords("calibrate_hand_eye", config)
    mount = config.get("mount", "eye-in-hand")
    T_passed = _poses("R_gripper2base", R_gripper2base, "t_gripper2base", t_gripper2base)
    T_ct = _poses("R_target2cam", R_target2cam, "t_target2cam", t_target2cam)
    _check_counts("R_gripper2base", T_passed.shape[0], "robot poses", "R_target2cam",
                  T_ct.shape[0], "camera poses")
    # Eye-to-hand, OpenCV recipe: what was passed is T_gripper_base; axxb wants
    # T_base_gripper.
    T_bg = _rigid_inverse(T_passed) if mount == "eye-to-hand" else T_passed
    try:
        est = calibrate(T_bg, T_ct, batch_refine=batch_refine, **config)
    except InvalidInputError as e:
        tol = config.get("orthonormal_tol", DEFAULTS["orthonormal_tol"])
        raise _user_names(e, {"T_base_gripper": T_bg, "T_camera_target": T_ct}, tol) from None
    if not est.ok:
        settings = {**DEFAULTS, **config}
        no_turn = (est.status == "too_few_motions" and not est.samples_accepted and
                   _largest_turn_deg(T_bg) < float(settings["gate_beta_deg"]))
        raise _degenerate(est, T_bg.shape[0], settings, position_span(T_bg),
                          _repeats(T_bg, T_ct), no_turn)
    X = est.X
    return X[:3, :3].copy(), X[:3, 3:4].copy()
