#!/usr/bin/env python3
"""Batch calibration through Python: axxb against cv2.calibrateHandEye, side by side.

For N = 25, 100, 400, 1600 poses of one noisy synthetic recording per N, prints the median
wall time of each solver over repeated runs and its error against the true X:

    axxb.calibrate(T_base_gripper[N,4,4], T_camera_target[N,4,4], mode=...)   (4x4 arrays;
        in fused mode, the default, the online estimate refined over the whole batch by
        axxb_refine_batch; "fused, online" is batch_refine=False, the online run alone)
    axxb.calibrate_hand_eye(R_g2b, t_g2b, R_t2c, t_t2c)   (cv2's lists, conversion included)
    cv2.calibrateHandEye(..., method=M) for each of OpenCV's five methods

and, at N = 400, whether axxb is at least 100x faster than every OpenCV method with an
error no worse than theirs (the "Must show" of issue 6). The speed is the timed
recording's; the errors are medians over --error-seeds recordings (default 25: that one
and 24 more, untimed; OpenCV's results on those are cached as bench/fused_bench.py caches
its own), since one draw's error moves by tens of percent from seed to seed, more than
the methods differ. "OpenCV's best" is the lowest median of the
five, per component. It is a benchmark, not a test: nothing is tuned to pass, and a "no"
is printed as a no. --sampling-seeds K repeats the verdict's comparison on K more
recordings (make bench: 75) and prints it beside the verdict, which stays the first 25's:
a median of 25 moves by ~7% from draw to draw, more than the methods differ.

Data: a robot at random poses in a 0.6 m box, orientations within 60 deg of a nominal
one (about random axes), eye-in-hand (or --mount eye-to-hand) with a random X; noise per
axis, Gaussian: robot 0.001 rad / 1 mm, camera 0.002 rad / 2 mm (issue 3's protocol).
OpenCV's methods use all N(N-1)/2 motion pairs, so they take O(N^2) time; --opencv-max-n
leaves them out above a size, and the output says what they would have taken there.

Run with the project's environment: .venv/bin/python bench/python_batch.py
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

try:
    import cv2
except ImportError:  # pragma: no cover
    sys.exit("python_batch.py needs opencv-python-headless (make venv installs it)")

import axxb

# the rigid-transform helpers the paper's scripts use too
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "paper"))
from common import inv, tf  # noqa: E402

import fused_bench as FB  # noqa: E402  (bench/, beside this script: its OpenCV cache)
import fused_oracle as oracle  # noqa: E402

METHODS = ["TSAI", "PARK", "HORAUD", "ANDREFF", "DANIILIDIS"]


def rot(rvec):
    return cv2.Rodrigues(np.asarray(rvec, dtype=np.float64))[0]


def random_rotation(rng, max_angle):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return rot(axis * rng.uniform(0, max_angle))


def noisy(rng, T, sr, st):
    out = T.copy()
    out[:3, :3] = rot(rng.normal(size=3) * sr) @ T[:3, :3]
    out[:3, 3] += rng.normal(size=3) * st
    return out


def recording(n, seed, mount):
    rng = np.random.default_rng(seed)
    X = tf(random_rotation(rng, np.pi), rng.uniform(-0.1, 0.1, 3))
    nominal = random_rotation(rng, np.pi)
    if mount == "eye-in-hand":
        other = tf(random_rotation(rng, np.pi), [0.9, 0.0, 0.0])  # T_base_target
    else:
        X = tf(X[:3, :3], rng.uniform(-1.0, 1.0, 3))  # T_base_camera
        other = tf(random_rotation(rng, np.pi), rng.uniform(-0.1, 0.1, 3))  # T_gripper_target
    A, B = [], []
    for _ in range(n):
        T = tf(random_rotation(rng, np.radians(60)) @ nominal,
               rng.uniform(-0.3, 0.3, 3) + [0.5, 0.0, 0.4])
        C = inv(X) @ inv(T) @ other if mount == "eye-in-hand" else inv(X) @ T @ other
        A.append(noisy(rng, T, 1e-3, 1e-3))
        B.append(noisy(rng, C, 2e-3, 2e-3))
    return X, np.array(A), np.array(B)


def cv2_inputs(A, B, mount):
    G = A if mount == "eye-in-hand" else np.array([inv(a) for a in A])  # OpenCV's recipe
    return ([g[:3, :3].copy() for g in G], [g[:3, 3:4].copy() for g in G],
            [b[:3, :3].copy() for b in B], [b[:3, 3:4].copy() for b in B])


def error(R, t, X):
    c = (np.trace(R.T @ X[:3, :3]) - 1) / 2
    return np.degrees(np.arccos(np.clip(c, -1, 1))), 1e3 * np.linalg.norm(np.ravel(t) - X[:3, 3])


def timed(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def oracle_error(mount, A, B, est, X):
    """{"oracle": error} of bench/fused_oracle.py's maximum-likelihood reference (told
    this recording's noise model, the same levels as bench/fused_streams.py's), started
    from axxb's X; {} when axxb gave none."""
    if not est.ok:
        return {}
    return {"oracle": FB.error(oracle.estimate(mount, A, B, est.X), X)}


def extra_errors(args, n, cache, first, count):
    """Errors on recordings args.seed + n + first ... + first + count - 1, untimed:
    {method: (rot, trans)} per recording, for the default mode, the efficient reference
    and OpenCV's five methods. OpenCV's results go through bench/fused_bench.py's cache
    (keyed by the exact inputs, in a process pool): at N = 400 the five cost about a
    minute a recording, so a cold run pays it once and make bench reruns in seconds."""
    recs = [recording(n, args.seed + n + k, args.mount) for k in range(first, first + count)]
    keys = [{m: cache.ask(m, FB.opencv_inputs(args.mount, A, B)) for m in METHODS}
            for _, A, B in recs]
    cache.run()
    out = []
    for (X, A, B), ks in zip(recs, keys):
        est = axxb.calibrate(A, B, mount=args.mount)
        online = axxb.calibrate(A, B, mount=args.mount, batch_refine=False)
        d = {"axxb": FB.error(est.X if est.ok else None, X),
             "axxb online": FB.error(online.X if online.ok else None, X)}
        d.update(oracle_error(args.mount, A, B, est, X))
        d.update({m: FB.error(cache.X(k), X) for m, k in ks.items()})
        out.append(d)
    return out


def medians(draws):
    """{method: median (rot, trans)} over recordings' {method: (rot, trans)}."""
    return {k: np.median([d[k] for d in draws], axis=0) for k in draws[0]}


def sampling_check(args, n, cache, draws):
    """The verdict's comparison on --sampling-seeds more recordings of the same protocol:
    how far its medians over --error-seeds recordings are the luck of those seeds. Not
    the verdict, which stays the one made first; printed beside it. Per set: each
    method's median rotation / translation error, "OpenCV's best" the lowest median of
    the five in that set, and how often axxb's error is at most that method's on the
    same recording."""
    more = extra_errors(args, n, cache, args.error_seeds, args.sampling_seeds)
    first = args.seed + n
    sets = [(f"the verdict's {len(draws)} (seeds {first}-{first + len(draws) - 1})", draws),
            (f"{len(more)} more (seeds {first + len(draws)}-{first + len(draws) + len(more) - 1})",
             more),
            (f"all {len(draws) + len(more)}", draws + more)]
    print(f"{n:5d}  sampling check (not the verdict): median errors, deg / mm")
    for label, ds in sets:
        med = medians(ds)
        cells = []
        for c, unit, digits in ((0, "deg", 4), (1, "mm", 3)):
            best = min(METHODS, key=lambda m: med[m][c])
            wins = np.mean([d["axxb"][c] <= d[best][c] for d in ds])
            cells.append(f"axxb {med['axxb'][c]:.{digits}f} {unit} against {best} "
                         f"{med[best][c]:.{digits}f} (axxb at most it on {100 * wins:.0f}%)")
        ref = (f"; reference {med['oracle'][0]:.4f} / {med['oracle'][1]:.3f}"
               if "oracle" in med else "")
        ref += f"; online alone {med['axxb online'][0]:.4f} / {med['axxb online'][1]:.3f}"
        print(f"{n:5d}    {label}: " + "; ".join(cells) + ref, flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[25, 100, 400, 1600])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--mount", choices=axxb.MOUNTS, default="eye-in-hand")
    ap.add_argument("--repeats", type=int, default=21, help="runs of each axxb solver")
    ap.add_argument("--cv2-seconds", type=float, default=10.0,
                    help="repeat an OpenCV method while its runs total under this (min 1 run)")
    ap.add_argument("--opencv-max-n", type=int, default=None,
                    help="leave OpenCV out above this N (it is O(N^2): minutes at 1600)")
    ap.add_argument("--cache", type=Path, default=FB.C.BUILD / "bench" / "opencv-cache.json",
                    help="OpenCV's results on the extra recordings (bench/fused_bench.py's)")
    ap.add_argument("--no-cache", action="store_true")
    ap.add_argument("--error-seeds", type=int, default=25,
                    help="recordings at N = 400 whose median errors the verdict compares "
                         "(the timed one and more, untimed; one draw's error moves by tens "
                         "of percent from seed to seed, and a median of 9 by ~15%%)")
    ap.add_argument("--sampling-seeds", type=int, default=0,
                    help="after the N = 400 verdict, its comparison on this many more "
                         "recordings (OpenCV's five on each: about a minute a recording "
                         "cold, then cached)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="processes for the verdict's extra recordings")
    args = ap.parse_args(argv)

    print(f"axxb {axxb.__version__}, OpenCV {cv2.__version__}, numpy {np.__version__}; "
          f"mount {args.mount}, seed {args.seed}, cv2 threads {cv2.getNumThreads()}")
    print("noise: robot 0.001 rad / 1 mm, camera 0.002 rad / 2 mm; error against the true X")
    header = f"{'N':>5}  {'solver':<28} {'time (ms)':>12} {'rot err (deg)':>14} " \
             f"{'trans err (mm)':>15} {'x faster':>9}"
    verdicts = []
    last_cv2 = None  # (N, OpenCV's times there) of the largest N they ran at
    for n in args.sizes:
        X, A, B = recording(n, args.seed + n, args.mount)
        inputs = cv2_inputs(A, B, args.mount)
        rows, ests = [], {}
        for mode in axxb.MODES:
            dt, est = timed(lambda: axxb.calibrate(A, B, mount=args.mount, mode=mode),
                            args.repeats)
            err = error(est.X[:3, :3], est.X[:3, 3], X) if est.ok else (np.nan, np.nan)
            rows.append((f"axxb.calibrate {mode}", dt, err, est.status))
            ests[mode] = est
        # the online estimate alone (a Calibrator's, the CLI's): what the batch
        # refinement adds, in time and error
        dt, est = timed(lambda: axxb.calibrate(A, B, mount=args.mount, batch_refine=False),
                        args.repeats)
        online_err = error(est.X[:3, :3], est.X[:3, 3], X) if est.ok else (np.nan, np.nan)
        rows.append(("axxb.calibrate fused, online", dt, online_err, est.status))
        dt, (R, t) = timed(lambda: axxb.calibrate_hand_eye(*inputs, mount=args.mount),
                           args.repeats)
        rows.append(("axxb.calibrate_hand_eye", dt, error(R, t, X), "ok"))
        theirs = []
        skip_cv2 = args.opencv_max_n is not None and n > args.opencv_max_n
        for m in ([] if skip_cv2 else METHODS):
            flag = getattr(cv2, "CALIB_HAND_EYE_" + m)
            t0 = time.perf_counter()
            R, t = cv2.calibrateHandEye(*inputs, method=flag)
            first = time.perf_counter() - t0
            reps = max(1, min(args.repeats, int(args.cv2_seconds / max(first, 1e-9))))
            dt = first if reps == 1 else timed(
                lambda: cv2.calibrateHandEye(*inputs, method=flag), reps)[0]
            theirs.append((f"cv2 {m}", dt, error(R, t, X), "ok"))
        fastest_cv2 = min((r[1] for r in theirs), default=float("nan"))
        print()
        print(header)
        for name, dt, (er, et), status in rows + theirs:
            speed = f"{fastest_cv2 / dt:9.0f}" if name.startswith("axxb") else ""
            note = "" if status == "ok" else f"  ({status})"
            print(f"{n:5d}  {name:<28} {dt * 1e3:12.3f} {er:14.4f} {et:15.3f} {speed}{note}",
                  flush=True)
        if skip_cv2:
            # what running them would cost, from the largest N that ran (each is O(N^2))
            if last_cv2:
                n0, times = last_cv2
                k = (n / n0) ** 2
                print(f"{n:5d}  (OpenCV left out: --opencv-max-n {args.opencv_max_n}; at "
                      f"N = {n0} its methods took {min(times):.3g}-{max(times):.3g} s each, "
                      f"so at N = {n} about {k * min(times):.3g}-{k * max(times):.3g} s "
                      f"each, {k * sum(times) / 60:.2g} min for the five)")
            else:
                print(f"{n:5d}  (OpenCV left out: --opencv-max-n {args.opencv_max_n})")
        elif theirs:
            last_cv2 = (n, [r[1] for r in theirs])
        if n == 400 and theirs:
            # the verdict is the default mode's: what axxb.calibrate gives without keywords
            default = f"axxb.calibrate {axxb.DEFAULTS['mode']}"
            name, dt, first_err, _ = next(r for r in rows if r[0] == default)
            draws = [dict({"axxb": first_err, "axxb online": online_err},
                          **{r[0][4:]: r[2] for r in theirs},
                          **oracle_error(args.mount, A, B, ests[axxb.DEFAULTS["mode"]], X))]
            cache = FB.OpenCV(None if args.no_cache else args.cache, args.jobs)
            draws += extra_errors(args, n, cache, 1, args.error_seeds - 1)
            med = medians(draws)
            (er, et) = med["axxb"]
            best_r = min(METHODS, key=lambda m: med[m][0])
            best_t = min(METHODS, key=lambda m: med[m][1])
            faster = fastest_cv2 / dt
            print(f"{n:5d}  median errors over {len(draws)} recordings (seeds {args.seed + n}"
                  f"-{args.seed + n + len(draws) - 1}), deg / mm: axxb {er:.4f} / {et:.3f}; "
                  + "; ".join(f"cv2 {m} {med[m][0]:.4f} / {med[m][1]:.3f}" for m in METHODS))
            print(f"{n:5d}  axxb's online estimate alone (batch_refine=False): "
                  f"{med['axxb online'][0]:.4f} / {med['axxb online'][1]:.3f}")
            if "oracle" in med:
                print(f"{n:5d}  the efficient reference (bench/fused_oracle.py: maximum "
                      f"likelihood told the noise model; no competitor, the floor an "
                      f"unbiased method reaches on average): {med['oracle'][0]:.4f} / "
                      f"{med['oracle'][1]:.3f}")
            if args.sampling_seeds:
                sampling_check(args, n, cache, draws)
            verdicts.append(
                f"N=400: {name} is {faster:.0f}x faster than the fastest OpenCV method "
                f"({'>= 100x: yes' if faster >= 100 else '>= 100x: NO'}); its median error "
                f"over {len(draws)} recordings {er:.4f} deg / {et:.3f} mm against OpenCV's "
                f"best {med[best_r][0]:.4f} deg ({best_r}) / {med[best_t][1]:.3f} mm "
                f"({best_t}): no worse: "
                f"{'yes' if er <= med[best_r][0] and et <= med[best_t][1] else 'NO'}")
    print()
    for v in verdicts:
        print(v)


if __name__ == "__main__":
    main()
