"""Shared by the paper-experiment scripts of bench/paper: the modes compared, how the C
tools are driven (build/axxb-sim | build/axxb, through subprocess), and the error and
residual measures. Nothing here is tuned to any result.

MODES is the one list to extend: every figure and table iterates over it. When the fused
estimator lands (`build/axxb --mode fused`), add "fused" to MODES; Figures 2 and 3 then
draw its curve, the real-experiment table gets its rows, and convergence.py draws the
convergence figure (it needs a mode in SIGMA_MODES that is also in MODES).
"""
from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("BUILD", ROOT / "build"))
if not BUILD.is_absolute():
    BUILD = ROOT / BUILD
AXXB = BUILD / "axxb"
SIM = BUILD / "axxb-sim"
def source_commit() -> str:
    """The commit the tools were built from, as generated documents name it, with a
    -dirty suffix when files outside docs/ have uncommitted changes (the document is then
    to be regenerated once they are committed). docs/ is left out: it holds what the
    benchmarks write, and a run of several rewrites it as it goes."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                              capture_output=True, text=True, check=True).stdout.strip()
        changed = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no",
                                  "--", ".", ":(exclude)docs"], cwd=ROOT,
                                 capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("-dirty" if changed else "")


def _path(var, default):
    p = Path(os.environ.get(var, default))
    return p if p.is_absolute() else ROOT / p


WORK = _path("BENCH_OUT", BUILD / "bench" / "paper")   # generated streams, JSON results
DOCS = _path("BENCH_DOCS", ROOT / "docs")              # RESULTS.md and figures/
FIGURES = DOCS / "figures"
REAL_DATA = Path(os.environ.get("REAL_DATA", ROOT / ".." / "shared" / "data" / "real"))

# ---- the modes compared (the one list to extend) -----------------------------------------
MODES = ["paper", "traditional", "fused"]
# Modes that exist in the design but not yet in build/axxb; RESULTS.md lists them as pending.
PLANNED_MODES = ["paper", "traditional", "fused"]
PENDING_MODES = [m for m in PLANNED_MODES if m not in MODES]
# Modes whose estimates do not depend on alpha, beta, d (run once per stream in a sweep).
THRESHOLD_FREE = {"traditional", "fused"}
# Modes whose estimate events carry a 1-sigma (the convergence figure draws the first).
SIGMA_MODES = ["fused"]

LABEL = {
    "paper": "selection (paper mode, Algorithm I)",
    "traditional": "traditional (Eq. 7 on consecutive motions)",
    "fused": "fused",
}
STYLE = {
    "paper": dict(color="C0", linestyle="-", marker="o", markersize=4),
    "traditional": dict(color="C3", linestyle="--"),
    "fused": dict(color="C2", linestyle="-", marker="s", markersize=4),
}

# ---- the seed's protocol -----------------------------------------------------------------
STATIONS = 1000
ROT_NOISE = 0.001      # axxb-sim's default: 0.1 % relative, on every rotation-matrix entry
TRANS_NOISE = 0.01     # axxb-sim's default: 1 % of |t|, on every translation coordinate
ALPHA_DEG = 30.0       # the library's defaults, the paper's alpha = beta = 30 deg
BETA_DEG = 30.0
D_M = 2.0              # the library's default d; it never binds on axxb-sim's streams


def sim_stream(seed: int, stations: int = STATIONS, extra=()) -> Path:
    """The generated stream for (seed, stations, extra), cached under WORK/streams."""
    tag = "_".join([f"n{stations}", f"s{seed}"] + [str(a).lstrip("-") for a in extra])
    path = WORK / "streams" / f"{tag}.txt"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        out = subprocess.run([str(SIM), "--stations", str(stations), "--seed", str(seed),
                              "--rot-noise", str(ROT_NOISE), "--trans-noise", str(TRANS_NOISE),
                              *map(str, extra)], check=True, capture_output=True).stdout
        tmp = path.with_suffix(".tmp")
        tmp.write_bytes(out)
        tmp.replace(path)
    return path


def run_axxb(stream: Path, mode: str, alpha_deg=ALPHA_DEG, beta_deg=BETA_DEG, d_m=D_M,
             extra=()):
    """build/axxb on one stream; returns (estimate events, summary event)."""
    cmd = [str(AXXB), "--mode", mode, "--alpha-deg", repr(float(alpha_deg)),
           "--beta-deg", repr(float(beta_deg)), "--max-translation", repr(float(d_m)),
           *map(str, extra), str(stream)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr.strip()}")
    estimates, summary = [], None
    for line in p.stdout.splitlines():
        e = json.loads(line)
        if e["event"] == "estimate":
            estimates.append(e)
        elif e["event"] == "summary":
            summary = e
    return estimates, summary


# ---- rigid math ----------------------------------------------------------------------------
def quat_to_R(q):
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def tf(R, t):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def inv(T):
    return tf(T[:3, :3].T, -T[:3, :3].T @ T[:3, 3])


def rot_angle(R):
    """Rotation angle in [0, pi] (arccos of the trace, clipped)."""
    return math.acos(max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0)))


def read_reference(path: Path):
    """The '# reference' X of a generated stream's header (None if it has none)."""
    with open(path) as f:
        for line in f:
            if not line.startswith("#"):
                return None
            if line.startswith("# reference"):
                v = [float(x) for x in line.split(":", 1)[1].split()[:7]]
                return tf(quat_to_R(v[3:7]), v[:3])
    return None


def read_stream(path: Path):
    """(mount, reference X or None, T_base_gripper[N,4,4], T_camera_target[N,4,4]) of a
    stream in the default layout (what the CLI reads; lines it would skip are skipped)."""
    mount, ref, bg, ct = "eye-in-hand", None, [], []
    for line in Path(path).read_text().splitlines():
        s = line.strip()
        if s.startswith("#"):
            if s.startswith("# mount:"):
                mount = s.split(":", 1)[1].split()[0]
            elif s.startswith("# reference"):
                v = [float(x) for x in s.split(":", 1)[1].split()[:7]]
                ref = tf(quat_to_R(v[3:7]), v[:3])
            continue
        f = s.replace(",", " ").split()
        if len(f) != 15:
            continue
        v = [float(x) for x in f]
        qa, qb = np.array(v[4:8]), np.array(v[11:15])
        if abs(np.linalg.norm(qa) - 1) > 1e-6 or abs(np.linalg.norm(qb) - 1) > 1e-6:
            continue
        bg.append(tf(quat_to_R(qa / np.linalg.norm(qa)), v[1:4]))
        ct.append(tf(quat_to_R(qb / np.linalg.norm(qb)), v[8:11]))
    return mount, ref, np.array(bg), np.array(ct)


def consecutive_motions(mount, T_bg, T_ct):
    """A_i, B_i for consecutive samples (i -> i+1), DESIGN.md section 1."""
    Q = T_bg if mount == "eye-in-hand" else np.array([inv(T) for T in T_bg])
    P = np.array([inv(T) for T in T_ct])
    A = np.array([inv(Q[i]) @ Q[i + 1] for i in range(len(Q) - 1)])
    B = np.array([inv(P[i]) @ P[i + 1] for i in range(len(P) - 1)])
    return A, B


# ---- measures ------------------------------------------------------------------------------
def errors_against(estimates, X_true):
    """Per calibration: ||R_hat - R||_F and |t - t_hat| / |t|."""
    R, t = X_true[:3, :3], X_true[:3, 3]
    er, et = [], []
    for e in estimates:
        X = np.array(e["X"])
        er.append(np.linalg.norm(X[:3, :3] - R))
        et.append(np.linalg.norm(X[:3, 3] - t) / np.linalg.norm(t))
    return np.array(er), np.array(et)


def rms(v):
    v = np.asarray(v, dtype=float)
    return float(np.sqrt(np.mean(v * v))) if v.size else float("nan")


def residuals(Xs, A, B):
    """Residuals of each X in Xs against each motion pair (A_i, B_i): the angle (rad) and
    the translation norm of (A_i X)^-1 (X B_i), arrays [len(Xs), len(A)]. The translation
    norm equals that of the translation column of A_i X - X B_i (rotations keep norms)."""
    Xs = np.asarray(Xs)
    if len(Xs) > 64:  # in chunks: the intermediates are [chunk, len(A), 3, 3]
        parts = [residuals(Xs[i:i + 64], A, B) for i in range(0, len(Xs), 64)]
        return np.vstack([p[0] for p in parts]), np.vstack([p[1] for p in parts])
    RA, tA, RB, tB = A[:, :3, :3], A[:, :3, 3], B[:, :3, :3], B[:, :3, 3]
    RX, tX = Xs[:, :3, :3], Xs[:, :3, 3]
    # A X = (RA RX, RA tX + tA); X B = (RX RB, RX tB + tX)
    RAX = np.einsum("mij,kjl->kmil", RA, RX)
    RXB = np.einsum("kij,mjl->kmil", RX, RB)
    tAX = np.einsum("mij,kj->kmi", RA, tX) + tA[None]
    tXB = np.einsum("kij,mj->kmi", RX, tB) + tX[:, None]
    # rotation of (A X)^-1 X B = RAX^T RXB; its trace
    tr = np.einsum("kmji,kmji->km", RAX, RXB)
    ang = np.arccos(np.clip((tr - 1.0) / 2.0, -1.0, 1.0))
    return ang, np.linalg.norm(tXB - tAX, axis=2)


def write_json(name, obj):
    WORK.mkdir(parents=True, exist_ok=True)
    (WORK / name).write_text(json.dumps(obj, indent=1, allow_nan=True))


def read_json(name):
    p = WORK / name
    return json.loads(p.read_text()) if p.exists() else None
