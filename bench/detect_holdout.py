"""Held-out prediction on the real image folders: how well does each method's X predict
where the target appears in an image it was not given?

The folders' references are ViSP's own calibrations, not ground truth, so closeness to
them measures agreement with one solver. This measures what a hand-eye calibration is
for instead. For each image k of a folder: calibrate on the other images; estimate the
constant transform Y of the chain (base->target eye-in-hand, gripper->target
eye-to-hand) from those images and that X, the same way for every method (chordal mean
of the rotations, mean of the translations); predict the camera->target pose of image
k from its robot pose, X and Y; project the target's points detected in image k through
the camera model and report the RMS distance, in pixels, to where they were detected.
The detection's own RMS (the pose fitted to the image itself) is the floor.

Methods: axxb's fused (default) and paper modes, and OpenCV's five calibrateHandEye
methods. Everything runs on axxb-detect's poses (python/axxb/detect.py).

    .venv/bin/python bench/detect_holdout.py [--images DIR] [--markdown]
"""
from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
import axxb  # noqa: E402  (the package installed in .venv: make venv)
from axxb import detect  # noqa: E402
from axxb._detect_pose import find_points  # noqa: E402

OPENCV = ("PARK", "HORAUD", "TSAI", "ANDREFF", "DANIILIDIS")
AXXB = (("axxb fused", {}), ("axxb paper", {"mode": "paper"}))


def mount_of(folder: Path) -> str:
    m = re.search(r"Mount:\s*(eye-in-hand|eye-to-hand)", (folder / "README.md").read_text())
    if not m:
        raise SystemExit(f"{folder}: no 'Mount:' line in its README")
    return m.group(1)


def chain(mount, A, X, B):
    """Y of each sample: T_base_target = A X B (eye-in-hand), T_gripper_target =
    A^-1 X B (eye-to-hand)."""
    if mount == "eye-in-hand":
        return A @ X @ B
    return np.linalg.inv(A) @ X @ B


def mean_pose(T):
    U, _, Vt = np.linalg.svd(T[:, :3, :3].sum(axis=0))
    R = U @ np.diag([1.0, 1.0, np.linalg.det(U @ Vt)]) @ Vt
    Y = np.eye(4)
    Y[:3, :3], Y[:3, 3] = R, T[:, :3, 3].mean(axis=0)
    return Y


def predict(mount, A_k, X, Y):
    """The camera->target pose of a sample with robot pose A_k."""
    if mount == "eye-in-hand":
        return np.linalg.inv(X) @ np.linalg.inv(A_k) @ Y
    return np.linalg.inv(X) @ A_k @ Y


def solve(method, mount, A, B):
    """X from samples A (T_base_gripper), B (T_camera_target), or None."""
    for name, kw in AXXB:
        if method == name:
            e = axxb.calibrate(A, B, mount=mount, **kw)
            return e.X if e.status == "ok" else None
    G = A if mount == "eye-in-hand" else np.linalg.inv(A)
    R, t = cv2.calibrateHandEye(G[:, :3, :3], G[:, :3, 3], B[:, :3, :3], B[:, :3, 3],
                                method=getattr(cv2, "CALIB_HAND_EYE_" + method))
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R, np.ravel(t)
    return X


def reprojection(T, obj, pts, cam):
    rvec, _ = cv2.Rodrigues(T[:3, :3])
    proj, _ = cv2.projectPoints(obj, rvec, T[:3, 3], cam.K, cam.dist)
    return float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - pts) ** 2, axis=1))))


def folder_rows(folder: Path):
    mount = mount_of(folder)
    cam = detect.load_camera(folder / "camera.json")
    target = detect.load_target(folder / "target.json")
    dets = detect.detect_poses(folder / "robot.txt", cam, target, on_skip="skip")
    A = np.array([d.T_base_gripper for d in dets])
    B = np.array([d.T_camera_target for d in dets])
    points = [find_points(cv2.imread(d.path), target) for d in dets]
    n = len(dets)
    rows = {"detection (floor)": [d.rms_px for d in dets]}
    for method in [m for m, _ in AXXB] + list(OPENCV):
        errs = []
        for k in range(n):
            keep = np.array([i for i in range(n) if i != k])
            X = solve(method, mount, A[keep], B[keep])
            if X is None:
                errs.append(np.inf)
                continue
            Y = mean_pose(chain(mount, A[keep], X, B[keep]))
            pts, obj = points[k]
            errs.append(reprojection(predict(mount, A[k], X, Y), obj, pts, cam))
        rows[method] = errs
    return mount, n, rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--images", default=os.environ.get("IMAGES", ROOT.parent / "shared" /
                                                                  "data" / "images"))
    ap.add_argument("--markdown", action="store_true", help="print a markdown table")
    args = ap.parse_args(argv)
    folders = sorted(p for p in Path(args.images).iterdir() if (p / "robot.txt").is_file())
    if not folders:
        raise SystemExit(f"no image folders in {args.images}")
    results = [(f.name, *folder_rows(f)) for f in folders]
    methods = list(results[0][3])
    if args.markdown:
        print("| method | " + " | ".join(f"{name} ({n} images)" for name, _, n, _ in results)
              + " |")
        print("|---" * (len(results) + 1) + "|")
        for m in methods:
            cells = [f"{np.median(r[m]):.2f} / {np.mean(r[m]):.2f} / {np.max(r[m]):.2f}"
                     for _, _, _, r in results]
            print(f"| {m} | " + " | ".join(cells) + " |")
        print("\nmedian / mean / max over the held-out images, px")
        return 0
    for name, mount, n, rows in results:
        print(f"{name} ({mount}, {n} images): held-out reprojection RMS, px")
        print(f"  {'method':18s} {'median':>7s} {'mean':>7s} {'max':>7s}   per image")
        for m, v in rows.items():
            print(f"  {m:18s} {np.median(v):7.2f} {np.mean(v):7.2f} {np.max(v):7.2f}   "
                  + " ".join(f"{x:.2f}" for x in v))
    return 0


if __name__ == "__main__":
    sys.exit(main())
