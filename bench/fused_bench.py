#!/usr/bin/env python3
"""axxb's fused mode against OpenCV's five calibrateHandEye methods: issue 3's "Must show".

A benchmark, not a test: nothing is tuned to pass, a miss is printed as MISS, and the exit
status is 0 whatever the verdicts.

1. Synthetic streams (bench/fused_streams.py: smooth random robot trajectories, robot
   noise 0.001 rad / 1 mm, camera noise 0.002 rad / 2 mm, 200 samples, 50 seeds, both
   mounts), clean and with 10% of the camera samples replaced by random camera poses.
   On each stream: axxb.calibrate in modes fused, paper and traditional (final estimate;
   fused as the online run ends, the verdicts' row, and also refined over the whole
   stream, "fused, batch", calibrate's default) and cv2.calibrateHandEye with each of TSAI, PARK, HORAUD, ANDREFF, DANIILIDIS, all fed
   every sample. Error against the true X: rotation angle of R_hat R^T (deg), translation
   norm (mm); medians over the seeds. A run whose status is not "ok" counts as an infinite
   error (it gave no estimate). "Best OpenCV" is taken per component: the lowest median
   rotation error of the five and, separately, the lowest median translation error (the
   strictest reading of "at or below the best method in both medians"). Targets: clean,
   fused <= best in both; with outliers, fused <= 0.5 x best in both.

2. Sigma coverage: over the fused runs, the fraction whose true rotation error is within
   1 and 2 x sigma_rot_deg, and translation error within 1 and 2 x sigma_trans_m (a run
   without an ok estimate counts as not covered). Issue 3's bands, for reference: within
   1 sigma 55-80%, within 2 sigma >= 90%.

2b. Sampling check (--extra-seeds, default 150): a 50-seed median moves by several percent
   from one draw of seeds to the next, more than the methods differ on clean streams. The
   clean comparison again on 150 more seeds of the same protocol (51-200) and on all 200,
   with the efficient reference of bench/fused_oracle.py (maximum likelihood told the true
   noise model) on each: how far the verdicts' seeds are from the average.

3. Real streams (each *.txt of ../shared/data/real, read by bench/paper/common.py). The
   motion set of a file: every pair i < j of an evenly spaced subsample of at most 150 of
   its samples (all samples for the short files). The consistency residual of an X: the
   median over that set of the rotation angle (deg) and translation norm (mm) of
   (A_ij X)^-1 (X B_ij) (common.residuals). axxb runs on the whole stream (it is online
   and constant-cost), OpenCV on the subsample (it is O(N^2) in samples). PASS when
   fused's status is "ok" and its residual is no worse than the best OpenCV one in both
   components (best again per component); a non-ok status is a MISS whatever its
   residuals, since axxb then does not claim an estimate.

OpenCV's results are cached in a file keyed by a hash of the exact inputs, the method and
the OpenCV version (default BUILD/bench/opencv-cache.json; --no-cache to recompute): they
do not depend on axxb, and at 200 samples the five methods cost ~15 s a stream, most of
the run. A cached result is the one OpenCV computed on the same bytes.

    fused_bench.py [--quick] [--seeds N] [--extra-seeds N] [--markdown PATH] [--jobs N]

Run with the project's environment: .venv/bin/python bench/fused_bench.py
"""
from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import os
import subprocess
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

try:
    import cv2
except ImportError:  # pragma: no cover
    sys.exit("fused_bench.py needs opencv-python-headless (make venv installs it)")

import axxb

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "paper"))
import common as C  # noqa: E402
import fused_streams as S  # noqa: E402
import fused_oracle as oracle  # noqa: E402

# axxb's rows: a name and its keywords. "fused" is the default configuration; the
# separable variant (refine=False) shows what the joint refinement does.
# "fused" is the online estimate (a Calibrator's, the CLI's), which the verdicts judge;
# "fused, batch" is calibrate's default, the online estimate refined over the whole
# stream by axxb_refine_batch.
AXXB_CONFIGS = {
    "fused": dict(mode="fused", batch_refine=False),
    "fused, no refine": dict(mode="fused", refine=False, batch_refine=False),
    "fused, batch": dict(mode="fused"),
    "paper": dict(mode="paper"),
    "traditional": dict(mode="traditional"),
}
AXXB_MODES = tuple(AXXB_CONFIGS)
CV_METHODS = ("TSAI", "PARK", "HORAUD", "ANDREFF", "DANIILIDIS")
CONDITIONS = ("clean", "outliers")
TARGET_RATIO = {"clean": 1.0, "outliers": 0.5}
COVERAGE_BANDS = "within 1 sigma 55-80%, within 2 sigma >= 90%"


# ---- solvers ---------------------------------------------------------------------------------
def opencv_inputs(mount, T_bg, T_ct):
    # OpenCV's eye-to-hand recipe: base2gripper where gripper2base is asked for.
    G = T_bg if mount == "eye-in-hand" else np.array([C.inv(T) for T in T_bg])
    return tuple(np.ascontiguousarray(a) for a in
                 (G[:, :3, :3], G[:, :3, 3], T_ct[:, :3, :3], T_ct[:, :3, 3]))


def opencv_key(method, inputs):
    h = hashlib.sha256(f"{method} {cv2.__version__}".encode())
    for a in inputs:
        h.update(np.asarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def run_opencv(task):
    key, method, inputs = task
    try:
        R, t = cv2.calibrateHandEye(*inputs, method=getattr(cv2, "CALIB_HAND_EYE_" + method))
        return key, C.tf(R, np.ravel(t)).tolist()
    except cv2.error:
        return key, None


class OpenCV:
    """OpenCV's X for many inputs, computed in a process pool, through the cache."""

    def __init__(self, path, jobs):
        self.path, self.jobs, self.todo = path, jobs, {}
        self.done = json.loads(path.read_text()) if path and path.exists() else {}
        self.computed = self.reused = 0

    def ask(self, method, inputs):
        k = opencv_key(method, inputs)
        if k in self.done:
            self.reused += 1
        else:
            self.todo[k] = (k, method, inputs)
        return k

    def run(self):
        # Longest first, so that the pool does not end on one long call.
        tasks = sorted(self.todo.values(), key=lambda t: -len(t[2][0]))
        if tasks:
            with Pool(self.jobs, initializer=cv2.setNumThreads, initargs=(1,)) as pool:
                for n, (k, X) in enumerate(pool.imap_unordered(run_opencv, tasks), 1):
                    self.done[k] = X
                    if n % 100 == 0:  # an interrupted cold run keeps most of its work
                        self.save()
            self.save()
        self.computed += len(tasks)
        self.todo = {}

    def save(self):
        if self.path:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            tmp = self.path.with_suffix(".tmp")
            tmp.write_text(json.dumps(self.done))
            tmp.replace(self.path)

    def X(self, key):
        X = self.done[key]
        return None if X is None else np.array(X)


def axxb_estimates(mount, T_bg, T_ct):
    return {m: axxb.calibrate(T_bg, T_ct, mount=mount, **kw) for m, kw in AXXB_CONFIGS.items()}


def error(X, X_true):
    if X is None:
        return np.inf, np.inf
    return (np.degrees(C.rot_angle(X[:3, :3] @ X_true[:3, :3].T)),
            1e3 * np.linalg.norm(X[:3, 3] - X_true[:3, 3]))


def best(values):
    """(method, value) of the lowest value among OpenCV's methods."""
    m = min(CV_METHODS, key=lambda k: values[k])
    return m, values[m]


# ---- tables, printed as text and written as markdown -----------------------------------
class Table:
    def __init__(self, title, columns, note=""):
        self.title, self.columns, self.note, self.rows = title, columns, note, []

    def add(self, *cells):
        self.rows.append([str(c) for c in cells])

    def text(self):
        w = [max(len(r[i]) for r in [self.columns] + self.rows) for i in range(len(self.columns))]

        def line(r):
            return "  ".join(c.ljust(w[i]) if i == 0 else c.rjust(w[i]) for i, c in enumerate(r))
        out = [self.title, line(self.columns)] + [line(r) for r in self.rows]
        return "\n".join(out + ([self.note] if self.note else []))

    def markdown(self):
        out = [f"## {self.title}", ""]
        if self.note:
            out += [self.note, ""]
        out += ["| " + " | ".join(self.columns) + " |",
                "|" + "|".join("---" if i == 0 else "---:" for i in range(len(self.columns))) + "|"]
        return "\n".join(out + ["| " + " | ".join(r) + " |" for r in self.rows])


def deg(v):
    return f"{v:.4f}"


def mm(v):
    return f"{v:.3f}"


def verdict(ok):
    return "PASS" if ok else "MISS"


# ---- 1 and 2: synthetic streams ----------------------------------------------------------
def synthetic(args, cv):
    """{(mount, condition): {method: [(rot deg, trans mm)] per seed}}, fused's errors over
    its sigmas, and the statuses of the axxb runs that gave no estimate."""
    runs = []
    for mount in S.MOUNTS:
        for seed in range(1, args.seeds + 1):
            clean = S.stream(seed, mount, n=args.samples)
            for cond, s in (("clean", clean), ("outliers", S.with_outliers(clean, args.outliers))):
                inputs = opencv_inputs(mount, s["T_bg"], s["T_ct"])
                keys = {m: cv.ask(m, inputs) for m in CV_METHODS}
                runs.append((mount, cond, s, axxb_estimates(mount, s["T_bg"], s["T_ct"]), keys))
    cv.run()
    errs, cover, statuses = {}, {}, {}
    for mount, cond, s, est, keys in runs:
        e = errs.setdefault((mount, cond), {m: [] for m in AXXB_MODES + CV_METHODS})
        for m, E in est.items():
            e[m].append(error(E.X if E.ok else None, s["X"]))
            if not E.ok:
                tally = statuses.setdefault((mount, m, cond), {})
                tally[E.status] = tally.get(E.status, 0) + 1
        for m, k in keys.items():
            e[m].append(error(cv.X(k), s["X"]))
        f = est["fused"]
        r, t = e["fused"][-1]
        cover.setdefault((mount, cond), []).append(
            (r / f.sigma_rot_deg, t / (1e3 * f.sigma_trans_m)) if f.ok else (np.inf, np.inf))
    return errs, cover, statuses


def synthetic_tables(args, errs, cover, statuses):
    tables = []
    n_out = int(round(args.outliers * args.samples))
    for mount in S.MOUNTS:
        t = Table(f"Synthetic, {mount}: median error against the true X over {args.seeds} seeds",
                  ["method", "clean rot (deg)", "clean trans (mm)",
                   "outliers rot (deg)", "outliers trans (mm)", "no estimate (clean / outliers)"],
                  f"{args.samples} samples a stream; outliers: {n_out} camera samples of "
                  f"{args.samples} replaced by random poses. A run without an ok estimate "
                  f"counts as an infinite error.")
        for m in AXXB_MODES + CV_METHODS:
            name = f"axxb {m}" if m in AXXB_MODES else f"cv2 {m}"
            cells, failed = [], []
            for cond in CONDITIONS:
                v = np.array(errs[(mount, cond)][m])
                cells += [deg(np.median(v[:, 0])), mm(np.median(v[:, 1]))]
                failed.append(str(int(np.sum(~np.isfinite(v[:, 0])))))
            t.add(name, *cells, " / ".join(failed))
        why = [f"axxb {m} {cond}: " + ", ".join(f"{n} {st}" for st, n in statuses[k].items())
               for m in AXXB_MODES for cond in CONDITIONS if (k := (mount, m, cond)) in statuses]
        if why:
            t.note += " Statuses of the runs without an estimate: " + "; ".join(why) + "."
        tables.append(t)
    v = Table("Synthetic verdicts: fused against the best OpenCV method per component",
              ["mount", "condition", "fused rot", "best cv2 rot", "ratio",
               "fused trans", "best cv2 trans", "ratio", "target", "verdict"],
              "Medians, deg and mm. Best cv2: the lowest median of the five methods, "
              "chosen separately for rotation and for translation. Target: fused/best <= "
              "the ratio given, in both components.")
    for mount in S.MOUNTS:
        for cond in CONDITIONS:
            med = {m: np.median(np.array(errs[(mount, cond)][m]), axis=0)
                   for m in ("fused",) + CV_METHODS}
            (mr, br), (mt, bt) = (best({m: med[m][i] for m in CV_METHODS}) for i in (0, 1))
            fr, ft = med["fused"]
            lim = TARGET_RATIO[cond]
            v.add(mount, cond, deg(fr), f"{deg(br)} {mr}", f"{fr / br:.2f}",
                  mm(ft), f"{mm(bt)} {mt}", f"{ft / bt:.2f}", f"<= {lim:g}",
                  verdict(fr <= lim * br and ft <= lim * bt))
    tables.append(v)
    p = Table("Synthetic, paired: fused against each best OpenCV method seed by seed",
              ["mount", "condition", "rot: fused better on", "median rot ratio",
               "trans: fused better on", "median trans ratio", "median's spread"],
              "The same streams, compared seed by seed with the method of the verdicts "
              "table: the fraction of seeds on which fused's error is lower, and the median "
              "over seeds of fused's error over the method's. Median's spread: the "
              "interquartile range over 1000 bootstrap resamples of the seeds of the "
              "fused/best ratio of medians (rotation, translation), how far a 50-seed "
              "median comparison moves from one draw of seeds to the next.")
    rng = np.random.default_rng(0)
    for mount in S.MOUNTS:
        for cond in CONDITIONS:
            e = {m: np.array(errs[(mount, cond)][m]) for m in ("fused",) + CV_METHODS}
            med = {m: np.median(e[m], axis=0) for m in e}
            cells = []
            spreads = []
            for i in (0, 1):
                bm, _ = best({m: med[m][i] for m in CV_METHODS})
                f, o = e["fused"][:, i], e[bm][:, i]
                cells += [f"{np.mean(f < o):.0%} ({bm})", f"{np.median(f / o):.2f}"]
                idx = rng.integers(0, len(f), (1000, len(f)))
                ratio = np.median(f[idx], axis=1) / np.median(o[idx], axis=1)
                q1, q3 = np.percentile(ratio, [25, 75])
                spreads.append(f"{q1:.2f}-{q3:.2f}")
            p.add(mount, cond, *cells, " / ".join(spreads))
    tables.append(p)
    c = Table("Sigma coverage of fused: fraction of runs with the true error within k sigma",
              ["mount", "condition", "runs", "rot <= 1 sigma", "rot <= 2 sigma",
               "trans <= 1 sigma", "trans <= 2 sigma", "no estimate"],
              f"sigma_rot_deg and sigma_trans_m of the final fused estimate (predicted RMS "
              f"of the rotation error angle and of the translation error norm). Issue 3's "
              f"bands (for its 200-trial test): {COVERAGE_BANDS}.")
    groups = [((mnt, cond), [cover[(mnt, cond)]]) for cond in CONDITIONS for mnt in S.MOUNTS]
    groups += [(("both", cond), [cover[(mnt, cond)] for mnt in S.MOUNTS]) for cond in CONDITIONS]
    for (mount, cond), parts in groups:
        z = np.vstack(parts)
        within = [f"{np.mean(z[:, col] <= k):.2f}" for col in (0, 1) for k in (1, 2)]
        c.add(mount, cond, len(z), *within, int(np.sum(~np.isfinite(z[:, 0]))))
    tables.append(c)
    return tables


# ---- 2b: the sampling check -------------------------------------------------------------
def sampling_check(args, cv, errs):
    """Clean streams only: {mount: {method: [(rot, trans)] over seeds 1..seeds+extra}},
    the issue's seeds first (their errors from errs), then the extra seeds; "oracle" is
    bench/fused_oracle.py's efficient reference, started from fused's X."""
    runs = []
    for mount in S.MOUNTS:
        for seed in range(args.seeds + 1, args.seeds + args.extra_seeds + 1):
            s = S.stream(seed, mount, n=args.samples)
            inputs = opencv_inputs(mount, s["T_bg"], s["T_ct"])
            keys = {m: cv.ask(m, inputs) for m in CV_METHODS}
            fused = axxb.calibrate(s["T_bg"], s["T_ct"], mount=mount, **AXXB_CONFIGS["fused"])
            runs.append((mount, s, fused, keys))
    cv.run()
    out = {}
    for mount in S.MOUNTS:
        e = out[mount] = {m: list(errs[(mount, "clean")][m]) for m in ("fused",) + CV_METHODS}
        e["oracle"] = []
        for seed in range(1, args.seeds + 1):
            s = S.stream(seed, mount, n=args.samples)
            X0 = axxb.calibrate(s["T_bg"], s["T_ct"], mount=mount, **AXXB_CONFIGS["fused"]).X
            e["oracle"].append(error(oracle.estimate(mount, s["T_bg"], s["T_ct"], X0), s["X"]))
    for mount, s, fused, keys in runs:
        e = out[mount]
        e["fused"].append(error(fused.X if fused.ok else None, s["X"]))
        for m, k in keys.items():
            e[m].append(error(cv.X(k), s["X"]))
        e["oracle"].append(error(oracle.estimate(mount, s["T_bg"], s["T_ct"], fused.X), s["X"]))
    return out


def sampling_table(args, check):
    n, total = args.seeds, args.seeds + args.extra_seeds
    t = Table("Sampling check, clean streams: the verdicts' comparison on more seeds, and "
              "the efficient reference",
              ["mount", "seeds", "fused rot", "oracle rot", "best cv2 rot", "fused trans",
               "oracle trans", "best cv2 trans", "fused <= best cv2"],
              f"Medians, deg and mm, over seed sets of the same protocol: 1-{n} are the "
              f"verdicts' seeds, {n + 1}-{total} more of them. Oracle: "
              f"maximum likelihood told the true noise model (bench/fused_oracle.py), no "
              f"method's competitor but the floor an unbiased estimator reaches on "
              f"average; a method below it on a seed set is below it by that set's luck. "
              f"Best cv2 is chosen per component and per seed set.")
    sets = [(f"1-{n}", slice(0, n)), (f"{n + 1}-{total}", slice(n, total)),
            (f"1-{total}", slice(0, total))]
    for mount in S.MOUNTS:
        e = {m: np.array(v) for m, v in check[mount].items()}
        for label, sl in sets:
            med = {m: np.median(v[sl], axis=0) for m, v in e.items()}
            (mr, br), (mt, bt) = (best({m: med[m][i] for m in CV_METHODS}) for i in (0, 1))
            fr, ft = med["fused"]
            t.add(mount, label, deg(fr), deg(med["oracle"][0]), f"{deg(br)} {mr}", mm(ft),
                  mm(med["oracle"][1]), f"{mm(bt)} {mt}", verdict(fr <= br and ft <= bt))
    return t


# ---- 3: real streams ------------------------------------------------------------------------
def subsample(n, at_most):
    return np.unique(np.linspace(0, n - 1, min(n, at_most)).round().astype(int))


def pair_motions(mount, T_bg, T_ct):
    """A_ij, B_ij for all i < j: common.consecutive_motions on the sequence i0 j0 i1 j1 ...,
    whose even motions are the pairs (one definition of a motion for every script)."""
    i, j = np.triu_indices(len(T_bg), 1)
    order = np.ravel(np.column_stack([i, j]))
    A, B = C.consecutive_motions(mount, T_bg[order], T_ct[order])
    return A[::2], B[::2]


def real(args, cv):
    files = sorted(Path(args.real_dir).glob("*.txt")) if Path(args.real_dir).is_dir() else []
    runs = []
    for f in files:
        mount, _, T_bg, T_ct = C.read_stream(f)
        idx = subsample(len(T_bg), args.real_max)
        inputs = opencv_inputs(mount, T_bg[idx], T_ct[idx])
        keys = {m: cv.ask(m, inputs) for m in CV_METHODS}
        runs.append((f, mount, T_bg, T_ct, idx, axxb_estimates(mount, T_bg, T_ct), keys))
    cv.run()
    out = []
    for f, mount, T_bg, T_ct, idx, est, keys in runs:
        A, B = pair_motions(mount, T_bg[idx], T_ct[idx])
        Xs = {m: E.X for m, E in est.items()}
        Xs.update({m: cv.X(k) for m, k in keys.items()})
        have = [m for m, X in Xs.items() if X is not None]
        rr, rt = C.residuals(np.array([Xs[m] for m in have]), A, B)
        res = {m: (np.inf, np.inf) for m in Xs}
        res.update({m: (np.degrees(np.median(rr[k])), 1e3 * np.median(rt[k]))
                    for k, m in enumerate(have)})
        out.append(dict(file=f.name, mount=mount, samples=len(T_bg), used=len(idx),
                        pairs=len(A), status={m: E.status for m, E in est.items()}, res=res))
    return out


def real_tables(args, rows):
    s = Table("Real streams: consistency residual of fused's final X against OpenCV's best",
              ["file", "mount", "samples", "subsample", "pairs", "fused status",
               "fused rot", "best cv2 rot", "fused trans", "best cv2 trans", "verdict"],
              f"Residual: median over the motion set (all pairs i < j of an evenly spaced "
              f"subsample of at most {args.real_max} samples) of the angle (deg) and the "
              f"translation norm (mm) of (A X)^-1 (X B). axxb runs on every sample, OpenCV "
              f"on the subsample. PASS: fused's status is ok and its residual is no worse "
              f"than the best OpenCV method's in both components (best chosen per "
              f"component). A status other than ok is a MISS: axxb claims no full estimate "
              f"then (its residual, of the X it holds, is shown all the same).")
    d = Table("Real streams: residual (deg / mm) of every method on the same motion set",
              ["file"] + [f"axxb {m}" for m in AXXB_MODES] + [f"cv2 {m}" for m in CV_METHODS],
              "axxb's status follows its residual when it is not ok.")
    passes = 0
    for r in rows:
        res = r["res"]
        (mr, br), (mt, bt) = (best({m: res[m][i] for m in CV_METHODS}) for i in (0, 1))
        fr, ft = res["fused"]
        ok = r["status"]["fused"] == "ok"
        good = fr <= br and ft <= bt
        passes += ok and good
        note = "" if ok else f" ({'residuals no worse' if good else 'residuals worse'})"
        s.add(r["file"], r["mount"], r["samples"], r["used"], r["pairs"], r["status"]["fused"],
              deg(fr), f"{deg(br)} {mr}", mm(ft), f"{mm(bt)} {mt}",
              verdict(ok and good) + note)
        d.add(r["file"], *[f"{deg(res[m][0])} / {mm(res[m][1])}" +
                           ("" if r["status"].get(m, "ok") == "ok" else f" ({r['status'][m]})")
                           for m in AXXB_MODES + CV_METHODS])
    s.note += f"\n\nPASS on {passes} of {len(rows)} files."
    return [s, d]


# ---- the report --------------------------------------------------------------------------
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="tiny sizes (2 seeds, 60 samples, real subsample of 40): a smoke run")
    ap.add_argument("--seeds", type=int, help="seeds per mount (default 50)")
    ap.add_argument("--samples", type=int, help="samples a synthetic stream (default 200)")
    ap.add_argument("--outliers", type=float, default=0.10,
                    help="fraction of camera samples replaced by random poses")
    ap.add_argument("--extra-seeds", type=int, help="more clean seeds a mount for the "
                    "sampling check (default 150; 0 leaves it out)")
    ap.add_argument("--real-max", type=int, help="samples of a real stream given to OpenCV "
                    "and spanning its motion set (default 150)")
    ap.add_argument("--real-dir", default=str(C.REAL_DATA))
    ap.add_argument("--markdown", type=Path, help="write the tables here as markdown")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="processes running OpenCV")
    ap.add_argument("--cache", type=Path, default=C.BUILD / "bench" / "opencv-cache.json")
    ap.add_argument("--no-cache", action="store_true")
    args = ap.parse_args(argv)
    for k, full, quick in (("seeds", 50, 2), ("samples", S.SAMPLES, 60), ("real_max", 150, 40),
                           ("extra_seeds", 150, 2)):
        if getattr(args, k) is None:
            setattr(args, k, quick if args.quick else full)

    t0 = time.perf_counter()
    cv = OpenCV(None if args.no_cache else args.cache, args.jobs)
    errs, cover, statuses = synthetic(args, cv)
    tables = synthetic_tables(args, errs, cover, statuses)
    if args.extra_seeds > 0:
        tables.append(sampling_table(args, sampling_check(args, cv, errs)))
    rows = real(args, cv)
    tables += real_tables(args, rows)
    wall = time.perf_counter() - t0

    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    info = (f"axxb {axxb.__version__} ({axxb.BACKEND}), OpenCV {cv2.__version__}, "
            f"numpy {np.__version__}; commit {C.source_commit()}, {stamp}")
    size = (f"{args.seeds} seeds x {len(S.MOUNTS)} mounts x {len(CONDITIONS)} conditions, "
            f"{args.samples} samples; real streams of {os.path.relpath(args.real_dir, C.ROOT)}")
    timing = (f"run time {wall:.0f} s with {args.jobs} OpenCV processes; OpenCV calls "
              f"computed {cv.computed}, from the cache {cv.reused}")
    print(info)
    print(size)
    for t in tables:
        print()
        print(t.text())
    print()
    print(timing)
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        md = ["# axxb fused against OpenCV (issue 3)", "",
              "Generated by `bench/fused_bench.py`; do not edit. Regenerate with "
              "`make bench-fused` (17-75 minutes cold, by machine, OpenCV being most of it; "
              "seconds once its results are cached), or by hand: "
              "`.venv/bin/python bench/fused_bench.py --markdown docs/FUSED.md`. "
              "The script's docstring says what is measured and how.", "",
              f"{info}.", "", f"{size}; {timing}."]
        for t in tables:
            md += ["", t.markdown()]
        args.markdown.write_text("\n".join(md) + "\n")


if __name__ == "__main__":
    main()
