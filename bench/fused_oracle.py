"""The efficient reference for bench/fused_bench.py: maximum likelihood with the true noise.

Not a competitor -- it is told the streams' noise model, which no calibration method
knows -- but a yardstick for what the data allow. Each sample i gives the chain
E_i = Y^-1 L_i X B_i = I, where L_i = T_base_gripper (eye-in-hand, Y = T_base_target) or
its inverse (eye-to-hand, Y = T_gripper_target) and B_i = T_camera_target. With
bench/fused_streams.py's noise (rotations right-multiplied by exp(w), w ~ N(0, s_r^2 I);
translations plus N(0, s_t^2 I); robot and camera apart) the residual
r_i = (log R_E, t_E) has, to first order, the covariance C_i = N_i S N_i^T, N_i its
Jacobian in the 12 noise terms. Gauss-Newton on (X, Y) minimises sum r_i^T C_i^-1 r_i
(the Gauss-Helmert form of the maximum-likelihood problem, exact to first order in the
noise: at 1-2 mrad and 1-2 mm the neglected terms are ~1e-3 of the error). Its error is
the floor an unbiased estimator reaches on average: a method below it on a set of seeds
is below it by the luck of those seeds.

Jacobians are central differences (a few lines, and no hand derivation to get wrong for
two mounts): h = 1e-6 against residuals of ~1e-3.
"""
from __future__ import annotations

import numpy as np

from fused_streams import CAMERA_NOISE, ROBOT_NOISE, exp_so3

H = 1e-6
ITERATIONS = 6


def _log_so3(R):
    """Rotation vectors [n, 3] of rotations R [n, 3, 3] (angles well below pi here)."""
    c = np.clip((np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    th = np.arccos(c)
    w = 0.5 * np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0],
                        R[:, 1, 0] - R[:, 0, 1]], axis=1)
    s = np.where(th < 1e-8, 1.0, th / np.where(th < 1e-8, 1.0, np.sin(th)))
    return w * s[:, None]


def _right(T, d):
    """T with its rotation right-multiplied by exp(d[:3]) and d[3:] added to its
    translation; T [..., 4, 4], d [..., 6] (broadcast)."""
    out = np.array(T, dtype=float, copy=True)
    out[..., :3, :3] = T[..., :3, :3] @ exp_so3(d[..., :3])
    out[..., :3, 3] = T[..., :3, 3] + d[..., 3:]
    return out


def _inv(T):
    out = np.zeros_like(T)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def _residual(mount, A, B, X, Y):
    L = A if mount == "eye-in-hand" else _inv(A)
    E = _inv(Y) @ L @ X @ B
    return np.concatenate([_log_so3(E[:, :3, :3]), E[:, :3, 3]], axis=1)


def _jacobian(f, n, dim):
    """[n, 6, dim] central differences of f(k, h) -> [n, 6], perturbing term k by h."""
    J = np.zeros((n, 6, dim))
    for k in range(dim):
        J[:, :, k] = (f(k, H) - f(k, -H)) / (2.0 * H)
    return J


def _unit(k, h, dim=6):
    d = np.zeros(dim)
    d[k] = h
    return d


def estimate(mount, T_bg, T_ct, X0):
    """X by weighted Gauss-Newton from X0, with the true per-sample covariances."""
    A, B = np.asarray(T_bg, float), np.asarray(T_ct, float)
    n = len(A)
    X = np.array(X0, dtype=float)
    L0 = A if mount == "eye-in-hand" else _inv(A)
    Y = L0[0] @ X @ B[0]
    S = np.diag([ROBOT_NOISE[0] ** 2] * 3 + [ROBOT_NOISE[1] ** 2] * 3 +
                [CAMERA_NOISE[0] ** 2] * 3 + [CAMERA_NOISE[1] ** 2] * 3)
    for _ in range(ITERATIONS):
        r = _residual(mount, A, B, X, Y)
        J = _jacobian(lambda k, h: _residual(mount, A, B, _right(X, _unit(k, h)), Y)
                      if k < 6 else _residual(mount, A, B, X, _right(Y, _unit(k - 6, h))),
                      n, 12)
        N = _jacobian(lambda k, h: _residual(mount, _right(A, _unit(k, h)), B, X, Y)
                      if k < 6 else _residual(mount, A, _right(B, _unit(k - 6, h)), X, Y),
                      n, 12)
        W = np.linalg.inv(N @ S @ np.swapaxes(N, 1, 2))
        JtW = np.swapaxes(J, 1, 2) @ W
        step = -np.linalg.solve((JtW @ J).sum(axis=0),
                                np.einsum("nij,nj->i", JtW, r))
        X, Y = _right(X, step[:6]), _right(Y, step[6:])
    return X
