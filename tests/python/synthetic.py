"""Synthetic hand-eye data for the tests: exact poses (AX = XB holds to rounding), with
optional noise. numpy only (no cv2, no axxb), seeded generators."""
from __future__ import annotations

from typing import Tuple

import numpy as np


def rot_from_rvec(r: np.ndarray) -> np.ndarray:
    """Rodrigues' formula (numpy; independent of the library under test)."""
    theta = float(np.linalg.norm(r))
    if theta < 1e-12:
        return np.eye(3)
    k = r / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * (K @ K)


def random_rotation(rng: np.random.Generator, max_angle: float = np.pi) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return rot_from_rvec(axis * rng.uniform(0.0, max_angle))


def tf(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def inv(T: np.ndarray) -> np.ndarray:
    R, t = T[:3, :3], T[:3, 3]
    return tf(R.T, -R.T @ t)


def rotation_angle(R: np.ndarray) -> float:
    c = (np.trace(R) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def perturb(rng: np.random.Generator, T: np.ndarray, rot_sigma: float,
            trans_sigma: float) -> np.ndarray:
    """T with a random rotation of rot_sigma rad per axis (left) and trans_sigma m per axis."""
    out = T.copy()
    out[:3, :3] = rot_from_rvec(rng.normal(size=3) * rot_sigma) @ T[:3, :3]
    out[:3, 3] = T[:3, 3] + rng.normal(size=3) * trans_sigma
    return out


def make_data(rng: np.random.Generator, n: int, mount: str = "eye-in-hand",
              max_angle: float = np.pi, rot_noise: float = 0.0, trans_noise: float = 0.0
              ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X, T_base_gripper[n], T_camera_target[n]) for a random X.

    eye-in-hand: X = T_gripper_camera, target fixed in the base:
        T_camera_target = X^-1 T_base_gripper^-1 T_base_target
    eye-to-hand: X = T_base_camera, target fixed on the gripper:
        T_camera_target = X^-1 T_base_gripper T_gripper_target
    Robot orientations are random rotations of up to max_angle about a random axis.
    Noise (Gaussian, per axis) is added to both poses after the exact ones are made.
    """
    if mount == "eye-in-hand":
        X = tf(random_rotation(rng), rng.uniform(-0.1, 0.1, 3))
        other = tf(random_rotation(rng), rng.uniform(-0.3, 0.3, 3) + [0.8, 0.0, 0.0])
    else:
        X = tf(random_rotation(rng), rng.uniform(-1.0, 1.0, 3))
        other = tf(random_rotation(rng), rng.uniform(-0.1, 0.1, 3))
    A, B = [], []
    for _ in range(n):
        T = tf(random_rotation(rng, max_angle), rng.uniform(-0.3, 0.3, 3) + [0.5, 0.0, 0.5])
        if mount == "eye-in-hand":
            C = inv(X) @ inv(T) @ other
        else:
            C = inv(X) @ T @ other
        if rot_noise or trans_noise:
            T = perturb(rng, T, rot_noise, trans_noise)
            C = perturb(rng, C, rot_noise, trans_noise)
        A.append(T)
        B.append(C)
    return X, np.array(A), np.array(B)


def opencv_inputs(T_base_gripper: np.ndarray, T_camera_target: np.ndarray, mount: str):
    """cv2.calibrateHandEye's four lists for these samples. Eye-to-hand follows OpenCV's
    recipe: base2gripper (the inverse robot poses) is passed as gripper2base."""
    G = T_base_gripper if mount == "eye-in-hand" else np.array([inv(T) for T in T_base_gripper])
    return ([g[:3, :3].copy() for g in G], [g[:3, 3:4].copy() for g in G],
            [c[:3, :3].copy() for c in T_camera_target],
            [c[:3, 3:4].copy() for c in T_camera_target])


def errors(R: np.ndarray, t: np.ndarray, X: np.ndarray) -> Tuple[float, float]:
    """(rotation error, rad; translation error, m) of (R, t) against X."""
    return rotation_angle(R.T @ X[:3, :3]), float(np.linalg.norm(np.ravel(t) - X[:3, 3]))
