"""Unknown camera scale (issue 4): axxb's scale estimate on VO-like streams, beside OpenCV.

A monocular visual odometry reports camera motions whose translations are right only up to
a scale. The streams:

- Robot: issue 3's smooth trajectory (bench/fused_streams.py), eye-in-hand, 300 samples;
  robot noise 0.001 rad / 1 mm on every pose.
- Camera: the true motions B_k between consecutive samples, each with its own noise, as
  odometry has it: rotation right-multiplied by exp(N(0, 0.002^2 I)), translation plus
  N(0, (0.01 |t_k|)^2 I) (1% of the step); then every translation times the scale. The
  camera poses fed to the pose-input methods are these motions composed from the first
  sample's camera frame (so they drift, as an odometry's do).
- Conditions: `constant` (one scale per stream, log-uniform in [0.1, 10]); `drift` (the
  scale grows linearly by 30% over the stream, as odometry scale drift does); `segments`
  (three segments of 100 samples, each with its own scale, 0.5x-2x apart, as after an
  odometry re-initialisation: axxb is told of the two breaks by axxb_chain_break and
  starts a new chain there; OpenCV gets the continuous pose chain).

Methods: axxb fused and paper with --unknown-scale (camera motions input); the same with
the scale known (the camera translations divided by the true scale of each step, and a
known-scale config) on the same streams; OpenCV's five calibrateHandEye methods fed every
fifth pose (OPENCV_EVERY, for time). None of OpenCV's methods models the scale, but Andreff's joint linear solve
absorbs one global scale into its unnormalised rotation block (vec(Rx) / L solves the
translation rows exactly), so under a constant scale its X is still right. The drift and
segment conditions show where that stops.

The issue's checks (printed, and PASS/FAIL): on `constant`, axxb fused's median relative
scale error is at most 2% and its median rotation and translation errors are at most 1.5x
those of the same streams with the scale known.

    .venv/bin/python bench/scale_bench.py [--seeds 50] [--markdown docs/SCALE.md]
"""
from __future__ import annotations

import argparse
import datetime
import os
import subprocess
import sys
import time
from multiprocessing import Pool

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "paper"))

import cv2  # noqa: E402
from axxb._axxb import ffi, lib  # noqa: E402

import fused_streams as S  # noqa: E402
from common import inv, source_commit, tf  # noqa: E402

N = 300
ROBOT_NOISE = (0.001, 0.001)       # rad, m
CAM_ROT_NOISE = 0.002              # rad a step
CAM_TRANS_NOISE = 0.01             # of the step's length
DRIFT = 0.3                        # scale growth over a stream, `drift`
SEGMENTS = 3
CONDITIONS = ("constant", "drift", "segments")
OPENCV = (("Tsai", cv2.CALIB_HAND_EYE_TSAI), ("Park", cv2.CALIB_HAND_EYE_PARK),
          ("Horaud", cv2.CALIB_HAND_EYE_HORAUD), ("Andreff", cv2.CALIB_HAND_EYE_ANDREFF),
          ("Daniilidis", cv2.CALIB_HAND_EYE_DANIILIDIS))
AXXB = ("axxb fused", "axxb paper")
# OpenCV forms the motions of all sample pairs: at 300 samples its five methods take ~36 s a
# stream here, so they get every fifth sample (60, ~1.4 s), which keeps the benchmark
# within its few minutes. Fewer samples cost them some noise averaging, not the scale
# effects this benchmark is about.
OPENCV_EVERY = 5


def vo_stream(seed, condition):
    """dict(T_bg, B (noisy scaled motions), P (their composition), scale per step,
    breaks (sample indices that start a new chain), X)."""
    rng = np.random.default_rng([seed, 4, CONDITIONS.index(condition)])
    yaw = rng.uniform(-np.pi, np.pi)
    R0 = S.exp_so3([0.0, 0.0, yaw]) @ S.exp_so3([np.pi, 0.0, 0.0])
    p0 = np.array([0.5, 0.0, 0.4]) + rng.uniform(-0.05, 0.05, 3)
    Rg = R0 @ S.exp_so3(S._smooth(rng, N, 0.5, 3))
    pos = p0 + S._smooth(rng, N, 0.15, 3)
    T_bg = np.array([tf(Rg[i], pos[i]) for i in range(N)])
    d = rng.normal(size=3)
    X = tf(S.random_rotation(rng), 0.1 * d / np.linalg.norm(d))
    T_bt = tf(S.random_rotation(rng), p0 + [0.0, 0.0, -0.5] + rng.uniform(-0.05, 0.05, 3))
    P_true = np.array([inv(inv(X) @ inv(T) @ T_bt) for T in T_bg])   # T_target_camera
    L0 = float(np.exp(rng.uniform(np.log(0.1), np.log(10.0))))
    k = np.arange(N)
    if condition == "constant":
        scale = np.full(N, L0)
        breaks = []
    elif condition == "drift":
        scale = L0 * (1.0 + DRIFT * k / (N - 1))
        breaks = []
    else:
        seg = N // SEGMENTS
        f = np.exp(rng.uniform(np.log(0.5), np.log(2.0), SEGMENTS))
        f[0] = 1.0
        scale = L0 * np.cumprod(f)[np.minimum(k // seg, SEGMENTS - 1)]
        breaks = [seg * j for j in range(1, SEGMENTS)]
    B = np.zeros((N, 4, 4))
    B[0] = np.eye(4)
    for i in range(1, N):
        b = inv(P_true[i - 1]) @ P_true[i]
        R = b[:3, :3] @ S.exp_so3(rng.normal(size=3) * CAM_ROT_NOISE)
        t = b[:3, 3] + rng.normal(size=3) * CAM_TRANS_NOISE * np.linalg.norm(b[:3, 3])
        B[i] = tf(R, scale[i] * t)
    T_bg = S._perturb(rng, T_bg, *ROBOT_NOISE)
    return dict(T_bg=T_bg, B=B, scale=scale, breaks=breaks, X=X, L0=L0)


def compose(B, breaks=()):
    """Camera poses P_k (T_target_camera) of the motions; a chain restarts at each break."""
    P = np.zeros_like(B)
    for i in range(len(B)):
        P[i] = np.eye(4) if i == 0 or i in breaks else P[i - 1] @ B[i]
    return P


def metric(B, scale):
    """The same motions with the scale known: translations divided by the true scale."""
    M = B.copy()
    M[:, :3, 3] /= scale[:, None]
    return M


def run_axxb(mode, T_bg, B, breaks, unknown_scale):
    """(X, scale, status name) from axxb, camera motions input."""
    cfg = ffi.new("axxb_config *")
    lib.axxb_config_default(cfg)
    cfg.mode = {"axxb fused": lib.AXXB_MODE_FUSED, "axxb paper": lib.AXXB_MODE_PAPER}[mode]
    cfg.camera_input = lib.AXXB_CAMERA_MOTIONS
    cfg.unknown_scale = 1 if unknown_scale else 0
    c = ffi.new("axxb_calib *")
    assert lib.axxb_init(c, cfg) == lib.AXXB_OK
    res = ffi.new("axxb_result *")
    lastc = ffi.new("int64_t *")
    counts = ffi.new("uint64_t[]", lib.AXXB_OUTCOME_COUNT)
    err = ffi.new("axxb_status *")
    cal = ffi.new("axxb_estimate *")  # the estimate of the last calibration, unused here
    T_bg = np.ascontiguousarray(T_bg, dtype=np.float64)
    B = np.ascontiguousarray(B, dtype=np.float64)
    edges = [0] + list(breaks) + [len(B)]
    for a, b in zip(edges[:-1], edges[1:]):
        if a > 0:
            lib.axxb_chain_break(c)
        n = lib.axxbpy_push_many(c, ffi.from_buffer("double[]", T_bg[a:b]),
                                 ffi.from_buffer("double[]", B[a:b]), b - a, res, lastc,
                                 cal, counts, err)
        assert n == b - a, (n, err[0])
    est = ffi.new("axxb_estimate *")
    st = lib.axxb_estimate_get(c, est)
    X = np.array([[est.X.m[r][q] for q in range(4)] for r in range(4)])
    return X, est.scale, ffi.string(lib.axxb_status_name(st)).decode()


def run_opencv(method, T_bg, P):
    T_ct = np.array([inv(p) for p in P])
    R, t = cv2.calibrateHandEye(T_bg[:, :3, :3], T_bg[:, :3, 3], T_ct[:, :3, :3],
                                T_ct[:, :3, 3], method=method)
    return tf(R, t.ravel())


def error(X, X_true):
    E = inv(X_true) @ X
    c = np.clip((np.trace(E[:3, :3]) - 1) / 2, -1.0, 1.0)
    return np.degrees(np.arccos(c)), 1000.0 * np.linalg.norm(X[:3, 3] - X_true[:3, 3])


def trial(task):
    condition, seed = task
    s = vo_stream(seed, condition)
    row = {}
    true_scale = s["scale"][-1]    # the scale of the last segment / the end of the drift
    for m in AXXB:
        X, sc, st = run_axxb(m, s["T_bg"], s["B"], s["breaks"], True)
        ok = st == "ok"
        row[m] = error(X, s["X"]) + ((abs(sc / true_scale - 1.0) if ok else np.inf),) \
            if ok else (np.inf, np.inf, np.inf)
        X, _, st = run_axxb(m, s["T_bg"], metric(s["B"], s["scale"]), [], False)
        row[m + ", scale known"] = error(X, s["X"]) + (np.nan,) if st == "ok" \
            else (np.inf, np.inf, np.nan)
    P = compose(s["B"])[::OPENCV_EVERY]
    for name, method in OPENCV:
        row["OpenCV " + name] = error(run_opencv(method, s["T_bg"][::OPENCV_EVERY], P),
                                      s["X"]) + (np.nan,)
    return condition, seed, row


ROWS = [r for m in AXXB for r in (m, m + ", scale known")] + ["OpenCV " + n for n, _ in OPENCV]


def fmt(v, digits):
    return "n/a" if np.isnan(v) else ("inf" if np.isinf(v) else f"{v:.{digits}f}")


def tables(results, seeds):
    lines, checks = [], []
    for cond in CONDITIONS:
        rows = [r for c, _, r in results if c == cond]
        lines.append(f"### {cond} ({len(rows)} streams of {N} samples)")
        lines.append("")
        lines.append("| method | median rotation error (deg) | median translation error (mm) "
                     "| median relative scale error (%) | failed |")
        lines.append("|---|---:|---:|---:|---:|")
        med = {}
        for name in ROWS:
            a = np.array([r[name] for r in rows], dtype=float)
            # no estimate: a status other than ok (axxb), or NaN in X (OpenCV's Daniilidis)
            good = np.isfinite(a[:, 0]) & np.isfinite(a[:, 1])
            failed = int(np.sum(~good))
            m = [float(np.median(a[good, j])) if good.any() else np.inf for j in range(3)]
            med[name] = m
            scale = "n/a" if np.isnan(m[2]) else fmt(100.0 * m[2], 3)
            lines.append(f"| {name} | {fmt(m[0], 4)} | {fmt(m[1], 3)} | {scale} | {failed} |")
        lines.append("")
        if cond == "constant":
            f, k = med["axxb fused"], med["axxb fused, scale known"]
            checks.append(("median relative scale error <= 2%", f[2] <= 0.02,
                           f"{100 * f[2]:.3f}%"))
            checks.append(("median rotation error <= 1.5x scale known", f[0] <= 1.5 * k[0],
                           f"{f[0]:.4f} vs {k[0]:.4f} deg ({f[0] / k[0]:.2f}x)"))
            checks.append(("median translation error <= 1.5x scale known", f[1] <= 1.5 * k[1],
                           f"{f[1]:.3f} vs {k[1]:.3f} mm ({f[1] / k[1]:.2f}x)"))
    lines.append("Checks (issue 4, `constant`, axxb fused with an unknown scale):")
    lines.append("")
    for what, ok, detail in checks:
        lines.append(f"- {'PASS' if ok else 'FAIL'}: {what}: {detail}")
    lines.append("")
    return lines, all(ok for _, ok, _ in checks)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--markdown", help="write the tables there (docs/SCALE.md)")
    args = ap.parse_args(argv)
    t0 = time.time()
    tasks = [(c, s) for c in CONDITIONS for s in range(1, args.seeds + 1)]
    with Pool(args.jobs) as pool:
        results = pool.map(trial, tasks, chunksize=4)
    body, ok = tables(results, args.seeds)
    took = time.time() - t0
    print("\n".join(body))
    print(f"({len(tasks)} streams in {took:.0f} s)")
    if args.markdown:
        head = [
            "# Unknown camera scale: axxb against OpenCV",
            "",
            "Generated by `bench/scale_bench.py` (`make bench-scale`) at commit "
            f"{source_commit()}, {datetime.date.today().isoformat()}, OpenCV {cv2.__version__}; "
            "do not edit by hand.",
            "",
            "Streams (details in the script's docstring): eye-in-hand, 300 samples, robot "
            "noise 0.001 rad / 1 mm; camera motions as visual odometry reports them, each "
            "with 0.002 rad of rotation noise and 1% of its length of translation noise, "
            "translations times an unknown scale (log-uniform in [0.1, 10]). axxb gets the "
            "motions (`--camera-input motions --unknown-scale`); the `scale known` rows "
            "get the same motions divided by their true scale, and a known-scale config; "
            "OpenCV's five methods get the composed camera poses (which drift, as "
            "odometry's do), every fifth sample (60: OpenCV forms all pairs' motions, and 300 "
            "samples take it ~36 s a stream). Errors are against the true X; the "
            "relative scale error is against the scale of the last step (with a drift or "
            "segments, the one the final estimate should have). `failed`: no estimate "
            "(axxb: a status other than ok; OpenCV: NaN in X); the medians are over the "
            "others.",
            "",
            "`drift`: the scale grows by 30% over the stream. `segments`: three segments "
            "with their own scales (0.5x to 2x apart), as after odometry re-initialisations; "
            "axxb is told of the breaks (axxb_chain_break) and starts a new chain at each, "
            "so its estimate comes from the last segment; OpenCV sees one continuous chain. "
            "Andreff's linear solve absorbs a constant scale into its unnormalised rotation "
            "block, so it is unaffected by `constant` and breaks under the other two; the "
            "rotation-first methods (Tsai, Park, Horaud, Daniilidis) take their translation "
            "from camera translations in the wrong unit even under `constant`.",
            "",
        ]
        with open(args.markdown, "w") as f:
            f.write("\n".join(head + body))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
