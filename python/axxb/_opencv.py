"""calibrate_hand_eye: cv2.calibrateHandEye's arguments and return values, axxb's solver.

Switching is one line:

    R, t = cv2.calibrateHandEye(R_gripper2base, t_gripper2base, R_target2cam, t_target2cam)
    R, t = axxb.calibrate_hand_eye(R_gripper2base, t_gripper2base, R_target2cam, t_target2cam)
"""
from __future__ import annotations

from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from ._arrays import as_real_array, check_finite
from ._axxb import ffi, lib
from ._core import MODES, calibrate
from ._errors import DegenerateError, InvalidInputError, from_status, status_code, strerror

__all__ = ["calibrate_hand_eye"]


def _rotations(name: str, R: Any) -> Tuple[np.ndarray, bool]:
    """(array, is_rvec): (N, 3, 3) matrices or (N, 3) rotation vectors."""
    try:
        arr = np.asarray(R)
        regular = arr.dtype.kind in "iuf"
    except (ValueError, TypeError):
        regular = False
    if regular:
        arr = as_real_array(name, arr)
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
    items: List[np.ndarray] = []
    for i, item in enumerate(R):
        a = as_real_array(f"{name}[{i}]", item)
        if a.shape == (3, 3):
            items.append(a)
        elif a.size == 3 and a.ndim <= 2:
            raise InvalidInputError(
                f"{name}[{i}]: a rotation vector among rotation matrices; use one form",
                argument=name, index=i)
        else:
            raise InvalidInputError(
                f"{name}[{i}]: expected a 3x3 rotation matrix or a 3-vector rotation vector, "
                f"got shape {a.shape}", argument=name, index=i)
    return np.ascontiguousarray(np.stack(items)), False


def _translations(name: str, t: Any, n: int) -> np.ndarray:
    try:
        arr = as_real_array(name, t)
    except InvalidInputError:
        arr = as_real_array(name, [np.asarray(x, dtype=float).reshape(-1) for x in t])
    if arr.ndim == 3 and arr.shape[1:] in ((3, 1), (1, 3)):
        arr = arr.reshape(-1, 3)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InvalidInputError(f"{name}: expected a list of 3-vectors (3 or 3x1), got an array "
                                f"of shape {arr.shape}", argument=name)
    if arr.shape[0] != n:
        raise InvalidInputError(f"{name}: {arr.shape[0]} translations for {n} rotations",
                                argument=name)
    return np.ascontiguousarray(arr)


def _poses(R_name: str, R: Any, t_name: str, t: Any) -> np.ndarray:
    """(N, 4, 4) transforms from OpenCV-style rotations and translations."""
    rot, is_rvec = _rotations(R_name, R)
    n = rot.shape[0]
    tr = _translations(t_name, t, n)
    check_finite(R_name, rot, batch=True)
    check_finite(t_name, tr, batch=True)
    T = np.zeros((n, 4, 4))
    if is_rvec:
        err = ffi.new("axxb_status *")
        done = lib.axxbpy_tf_from_rvec_many(ffi.from_buffer("double[]", T, require_writable=True),
                                            ffi.from_buffer("double[]", tr),
                                            ffi.from_buffer("double[]", rot), n, err)
        if err[0] != lib.AXXB_OK:  # pragma: no cover - finiteness was checked above
            raise from_status(err[0], argument=R_name, index=int(done))
    else:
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


def calibrate_hand_eye(
    R_gripper2base: Sequence[Any],
    t_gripper2base: Sequence[Any],
    R_target2cam: Sequence[Any],
    t_target2cam: Sequence[Any],
    *,
    method: Optional[int] = None,
    **config: Any,
) -> Tuple[np.ndarray, np.ndarray]:
    """Drop-in for cv2.calibrateHandEye: same arguments, same return values.

    R_gripper2base, R_target2cam: lists (or arrays) of 3x3 rotation matrices, or of
    rotation vectors (3, 3x1 or 1x3; Rodrigues, as OpenCV's rvec). t_gripper2base,
    t_target2cam: lists of translations (3 or 3x1). Returns (R_cam2gripper 3x3,
    t_cam2gripper 3x1), float64.

    Eye-to-hand works as in OpenCV: pass base2gripper (the inverse robot poses) where
    gripper2base is expected, and the result is cam2base, the camera in the robot base.
    In axxb's terms that is mount="eye-to-hand" with T_base_gripper the inverse of what
    was passed; you may say mount="eye-to-hand" here, with the same (OpenCV) inputs, and
    get the same cam2base: the mount changes only which frames the arguments are read in,
    not what you pass.

    config: the keywords of axxb.Calibrator (mode, alpha_deg, beta_deg, ...). There is no
    OpenCV method: passing method= raises TypeError.

    Raises InvalidInputError (a ValueError) for bad input, naming the argument and index,
    and DegenerateError when the data determine no estimate (fewer than three poses, or no
    pair of motions passing the selection rules and the degeneracy test) rather than
    returning an arbitrary matrix as OpenCV may.
    """
    if method is not None:
        raise TypeError(
            "axxb.calibrate_hand_eye has no OpenCV method argument: drop it; axxb's solver is "
            "chosen with mode= (" + ", ".join(repr(m) for m in MODES) + ")")
    mount = config.get("mount", "eye-in-hand")
    T_passed = _poses("R_gripper2base", R_gripper2base, "t_gripper2base", t_gripper2base)
    T_ct = _poses("R_target2cam", R_target2cam, "t_target2cam", t_target2cam)
    if T_ct.shape[0] != T_passed.shape[0]:
        raise InvalidInputError(
            f"R_target2cam: {T_ct.shape[0]} camera poses for {T_passed.shape[0]} robot poses",
            argument="R_target2cam")
    # Eye-to-hand, OpenCV recipe: what was passed is T_gripper_base; axxb wants
    # T_base_gripper.
    T_bg = _rigid_inverse(T_passed) if mount == "eye-to-hand" else T_passed
    est = calibrate(T_bg, T_ct, **config)
    if not est.ok:
        code = status_code(est.status)
        if est.mode == "fused" and est.status == "too_few_motions":
            hint = ("the outlier gate judges poses against each other from about 6 on, "
                    "and uses none it could not judge: add poses, or pass gate_sigmas=0 to "
                    "use them untested")
        else:
            hint = ("too few poses, or no motion pair passing the selection rules; try more "
                    "varied rotations, smaller alpha_deg/beta_deg, or mode='traditional'")
        raise DegenerateError(
            f"{strerror(code)}: no estimate from {T_bg.shape[0]} poses with mode="
            f"{est.mode!r} ({hint})", code=code)
    X = est.X
    return X[:3, :3].copy(), X[:3, 3:4].copy()

