"""Noisy synthetic streams for bench/fused_bench.py: issue 3's protocol.

The protocol of the design study (docs/design/fused-study/), reimplemented with numpy
alone: the study drew its rotations with scipy, so the streams here are statistically the
same but not bit-identical to the study's.

- Robot: a smooth random trajectory, tool pointing down. Orientation offsets and positions
  are, per axis, a sum of three sinusoids of 0.5-2.5 cycles over the stream, about
  +-0.5 rad and +-0.15 m (consecutive samples ~1.3 deg apart at 200 samples).
- Eye-in-hand: X = T_gripper_camera, a random rotation and 0.1 m offset; a fixed target
  ~0.5 m below the nominal pose. Eye-to-hand: X = T_base_camera, a random pose about
  1.1 m from the base; a target rigidly on the gripper.
- Noise, per-axis Gaussian: robot 0.001 rad (right-multiplied) / 1 mm, camera
  0.002 rad / 2 mm.
- Outliers: a fraction of camera samples (never the first two) replaced by random camera
  poses, uniformly random rotations ~0.7 m in front of the camera.

Everything is a function of (seed, mount): a stream with outliers is its clean stream with
those samples replaced, so the two conditions differ only in the outliers.
"""
from __future__ import annotations

import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "paper"))
from common import inv, tf  # noqa: E402

SAMPLES = 200
ROBOT_NOISE = (0.001, 0.001)    # rad, m
CAMERA_NOISE = (0.002, 0.002)   # rad, m
MOUNTS = ("eye-in-hand", "eye-to-hand")


def exp_so3(w):
    """Rotation matrices [..., 3, 3] of rotation vectors w [..., 3] (Rodrigues)."""
    w = np.asarray(w, dtype=float)
    th = np.linalg.norm(w, axis=-1)[..., None, None]
    K = np.zeros(w.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    K = K - np.swapaxes(K, -1, -2)
    # The series forms keep the tiny noise rotations exact where sin(th)/th is 0/0.
    small = th < 1e-4
    safe = np.where(small, 1.0, th)
    a = np.where(small, 1 - th ** 2 / 6, np.sin(safe) / safe)
    b = np.where(small, 0.5 - th ** 2 / 24, (1 - np.cos(safe)) / safe ** 2)
    return np.eye(3) + a * K + b * (K @ K)


def random_rotation(rng):
    """A uniformly random rotation (a normalised Gaussian quaternion)."""
    q = rng.normal(size=4)
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _smooth(rng, n, amp, dim):
    s = np.arange(n)[:, None] / n
    out = np.zeros((n, dim))
    for _ in range(3):
        f, ph, a = rng.uniform(0.5, 2.5, dim), rng.uniform(0, 2 * np.pi, dim), \
            rng.uniform(0.3, 1.0, dim)
        out += a * np.sin(2 * np.pi * f * s + ph)
    return amp * out / 1.5


def _perturb(rng, T, sr, st):
    n = len(T)
    R = T[:, :3, :3] @ exp_so3(rng.normal(size=(n, 3)) * sr)
    t = T[:, :3, 3] + rng.normal(size=(n, 3)) * st
    return np.array([tf(R[i], t[i]) for i in range(n)])


def stream(seed, mount, n=SAMPLES, rot_amp=0.5, pos_amp=0.15):
    """dict(T_bg[n,4,4], T_ct[n,4,4] noisy, X true, mount, seed) for (seed, mount)."""
    rng = np.random.default_rng([seed, MOUNTS.index(mount)])
    yaw = rng.uniform(-np.pi, np.pi)
    R0 = exp_so3([0.0, 0.0, yaw]) @ exp_so3([np.pi, 0.0, 0.0])
    p0 = np.array([0.5, 0.0, 0.4]) + rng.uniform(-0.05, 0.05, 3)
    Rg = R0 @ exp_so3(_smooth(rng, n, rot_amp, 3))
    pos = p0 + _smooth(rng, n, pos_amp, 3)
    T_bg = np.array([tf(Rg[i], pos[i]) for i in range(n)])
    if mount == "eye-in-hand":
        d = rng.normal(size=3)
        X = tf(random_rotation(rng), 0.1 * d / np.linalg.norm(d))
        T_bt = tf(random_rotation(rng), p0 + [0.0, 0.0, -0.5] + rng.uniform(-0.05, 0.05, 3))
        T_ct = np.array([inv(X) @ inv(T) @ T_bt for T in T_bg])
    else:
        X = tf(random_rotation(rng), [1.1, 0.0, 0.7] + rng.normal(size=3) * 0.3)
        T_gt = tf(random_rotation(rng), rng.normal(size=3) * 0.06)
        T_ct = np.array([inv(X) @ T @ T_gt for T in T_bg])
    return dict(T_bg=_perturb(rng, T_bg, *ROBOT_NOISE), T_ct=_perturb(rng, T_ct, *CAMERA_NOISE),
                X=X, mount=mount, seed=seed)


def with_outliers(s, fraction):
    """A copy of stream s with round(fraction n) camera samples replaced by random poses;
    which ones and the poses depend only on the stream's (seed, mount)."""
    rng = np.random.default_rng([s["seed"], MOUNTS.index(s["mount"]), 1])
    n = len(s["T_ct"])
    idx = rng.choice(np.arange(2, n), int(round(fraction * n)), replace=False)
    T_ct = s["T_ct"].copy()
    for i in idx:
        T_ct[i] = tf(random_rotation(rng), rng.uniform(-0.5, 0.5, 3) + [0.0, 0.0, 0.7])
    return dict(s, T_ct=T_ct, outliers=np.sort(idx))
