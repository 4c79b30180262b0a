"""The documented usage of axxb, for a type checker: README.md ("In Python"),
python/README.md ("Five lines", "API") and docs/detect.md ("Python"), written out with
inputs of the kinds those say. test_typing_mypy.py runs mypy on this file and wants no
error, and runs the functions that need no files on synthetic poses (pytest collects
no test from this file). The annotated assignments hold the types the docs give the
results."""
import copy
import pickle
from typing import Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

import axxb

Poses = npt.NDArray[np.float64]  # (N, 4, 4)


def batch(T_base_gripper: Poses, T_camera_target: Poses) -> None:
    est = axxb.calibrate(T_base_gripper, T_camera_target, mount="eye-in-hand")
    print(est.status, est.X)
    est = axxb.calibrate(T_base_gripper, T_camera_target, t=np.arange(len(T_base_gripper)),
                         batch_refine=False, mode="paper", alpha_deg=30)
    fields(est)


def fields(est: axxb.Estimate) -> None:
    X: np.ndarray = est.X
    status: str = est.status
    ok: bool = est.ok
    sample: int = est.sample
    t: Optional[float] = est.t
    calibrations: int = est.calibrations
    residuals: Tuple[float, float] = (est.residual_rot_rad, est.residual_trans_m)
    conditioning: float = est.pair_conditioning
    mount: str = est.mount
    mode: str = est.mode
    R: np.ndarray = est.rotation
    p: np.ndarray = est.translation
    covariance: Optional[np.ndarray] = est.covariance
    sigmas: Tuple[Optional[float], Optional[float]] = (est.sigma_rot_deg, est.sigma_trans_m)
    consistency: Tuple[Optional[float], Optional[float]] = (est.consistency_rot_deg,
                                                            est.consistency_trans_m)
    counts: List[Optional[int]] = [est.samples_accepted, est.rejected_screw,
                                   est.rejected_residual, est.keyframes_evicted,
                                   est.pending_dropped, est.stats_restarts,
                                   est.stream_changes, est.x_changes, est.segment_start,
                                   est.chain_restarts]
    scale: Tuple[Optional[float], Optional[float]] = (est.scale, est.scale_sigma)
    contradiction: Optional[str] = est.contradiction
    axis: Optional[np.ndarray] = est.unobservable_axis
    if est.batch is not None:
        fit_ok: bool = est.batch.ok
        print(est.batch.status, est.batch.samples_used, est.batch.samples_rejected)
    print(X, status, ok, sample, t, calibrations, residuals, conditioning, mount, mode, R, p,
          covariance, sigmas, consistency, counts, scale, contradiction, axis)


def from_opencv(T_base_gripper: Poses, T_camera_target: Poses) -> None:
    # lists of 3x3 matrices and of 3x1 vectors, as cv2 takes them
    R, t = axxb.calibrate_hand_eye([T[:3, :3] for T in T_base_gripper],
                                   [T[:3, 3:] for T in T_base_gripper],
                                   [T[:3, :3] for T in T_camera_target],
                                   [T[:3, 3:] for T in T_camera_target])
    print(R @ t)
    # arrays: (N, 3, 3) and (N, 3) slices of the (N, 4, 4) poses
    bg, ct = T_base_gripper, T_camera_target
    R, t = axxb.calibrate_hand_eye(bg[:, :3, :3], bg[:, :3, 3], ct[:, :3, :3], ct[:, :3, 3],
                                   mount="eye-in-hand", batch_refine=None)
    print(R, t)


def online(T_base_gripper: Poses, T_camera_target: Poses) -> None:
    cal = axxb.Calibrator(mount="eye-in-hand", mode="fused", gate_sigmas=np.float32(4),
                          search_cap=np.int64(300), refine=np.True_)
    for i, (a, b) in enumerate(zip(T_base_gripper, T_camera_target)):
        try:
            est = cal.push(a, b, t=0.1 * i)
        except axxb.InvalidInputError as e:
            print(e.status, e.argument, e.index)
            continue
        if est is not None:
            print(est.X)
        print(cal.last_result, cal.last_outcome)
    est = cal.push(T_base_gripper[0], T_camera_target[0], t=np.float64(1.5))
    last = cal.push_many(T_base_gripper, T_camera_target, t=np.arange(len(T_base_gripper)))
    if last is not None:
        fields(last)
    outcomes: Dict[str, int] = cal.outcome_counts
    current: axxb.Estimate = cal.estimate
    current = cal.refresh()
    twin = pickle.loads(pickle.dumps(copy.deepcopy(copy.copy(cal))))
    cal.reset()
    print(outcomes, current, twin, axxb.DEFAULTS["mount"])


def streams() -> None:
    for sample in axxb.read_stream("stream.txt", layout="quat"):
        print(sample.t, sample.T_base_gripper, sample.T_camera_target)
    est = axxb.calibrate_file("stream.txt", mount="auto", batch_refine=True,
                              on_bad_line="skip")
    print(est.X)


def conversions() -> None:
    T = axxb.from_quat([0.1, 0.2, 0.3], [0.0, 0.0, 0.0, 1.0])
    q = axxb.to_quat(T)
    T = axxb.from_rvec([0.1, 0.2, 0.3], [0.0, 0.0, 0.1])
    r = axxb.to_rvec(T)
    axxb.check_pose(T)
    print(q, r)


def detect() -> None:
    try:
        dets = axxb.detect_poses("robot.txt", camera="camera.json", target="target.json")
    except axxb.DetectError as e:
        print(e)
        return
    skipped: List[axxb.Skipped] = dets.skipped
    est = dets.calibrate(mount="eye-in-hand", mode="paper")
    fields(est)
    print(len(dets), [round(d.rms_px, 3) for d in dets], skipped)
    dets.write("poses.txt")
    bg, ct = dets.T_base_gripper, dets.T_camera_target
    print(np.round(est.X[:3, 3], 5), bg[:, :3, :3], ct[:, :3, 3])
    p = axxb.detect_target("image-1.png", axxb.load_camera("camera.json"),
                           axxb.load_target({"type": "chessboard", "inner_corners": [9, 6],
                                             "square_m": 0.0236}))
    p = axxb.detect_target("image-1.png", "camera.json", "target.json")
    print(p.T_camera_target, p.rms_px, p.alt_rms_px, p.ambiguous, p.image_points)
