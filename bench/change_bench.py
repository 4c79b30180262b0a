#!/usr/bin/env python3
"""change_bench.py -- the fused mode's change watch (axxb_estimate.stream_changes) on
axxb-sim streams whose camera moves on its mount, or whose target moves, halfway through
(--move-at), against the same CLI built without the watch (-DAXXB_NO_CHANGE_WATCH), and
against a calibrator given only the samples after the move (what a user who knew would
run). Prints one markdown table a condition and the control (streams that do not move).

  python3 bench/change_bench.py [--seeds N] [--build build] [--nowatch build/bench/axxb-nowatch]

Each cell: SEEDS streams a mount; the move is 5 deg and 20 mm (axxb-sim's default).
Columns: called (streams with exactly one change called), right X verdict (x_changes 1
for a moved camera, 0 for a moved target), median samples from the move to the call,
streams ending ok, and the median final error against the X after the move, of axxb
with the watch, without it, and of the samples after the move alone.
"""
import argparse
import datetime
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "paper"))
from common import source_commit  # noqa: E402

WARN = re.compile(r":(\d+): warning: the stream changed")


def run(cmd, stdin=None):
    return subprocess.run(cmd, input=stdin, capture_output=True, text=True, check=False)


def summary(stdout):
    for line in reversed(stdout.splitlines()):
        if '"event":"summary"' in line:
            return json.loads(line)
    raise RuntimeError("no summary")


def error_of(score, stream, out):
    """(rotation deg, translation mm) of the summary's X against the stream's reference."""
    r = run([score, stream, out])
    m = re.search(r"rotation ([0-9.eE+-]+) deg, translation ([0-9.eE+-]+) mm", r.stdout)
    return (float(m.group(1)), float(m.group(2))) if m else (float("inf"), float("inf"))


def one(build, nowatch, mount, move, substeps, outliers, seed, tmp):
    n = 400 if substeps == 1 else 2000
    at = n // 2
    sim = [f"{build}/axxb-sim", "--seed", str(seed), "--mount", mount, "--stations", str(n),
           "--substeps", str(substeps), "--outliers", str(outliers)]
    if move != "none":
        sim += ["--move-at", str(at), "--move", move]
    text = run(sim).stdout
    stream = tmp / "s.txt"
    stream.write_text(text)
    lines = text.splitlines()
    header = [i for i, l in enumerate(lines) if not l.startswith("#")][0]
    res = {}
    for name, binary in (("watch", f"{build}/axxb"), ("nowatch", nowatch)):
        r = run([binary, "--mount", mount, str(stream)])
        out = tmp / f"{name}.out"
        out.write_text(r.stdout)
        s = summary(r.stdout)
        m = WARN.search(r.stderr)
        res[name] = dict(status=s["status"], changes=s["gate"].get("stream_changes", 0),
                         x_changes=s["gate"].get("x_changes", 0),
                         called_at=(int(m.group(1)) - header - 1) if m else None,
                         err=error_of(f"{build}/axxb-score", str(stream), str(out)))
    if move != "none":  # the samples after the move alone, with the header's reference
        after = "\n".join(lines[:header] + lines[header + at:]) + "\n"
        s2 = tmp / "after.txt"
        s2.write_text(after)
        r = run([f"{build}/axxb", "--mount", mount, str(s2)])
        out = tmp / "after.out"
        out.write_text(r.stdout)
        res["after"] = dict(err=error_of(f"{build}/axxb-score", str(s2), str(out)))
    res["at"] = at
    return res


def moved_real(path, at, move, tmp):
    """The real stream at path with axxb-sim's move (5 deg about (0.6, 0, 0.8), 20 mm
    along (1, -2, 2) / 3) applied to every camera pose from data line `at` on: the
    camera moved on its mount (T_camera_target <- D T_camera_target) or the target
    (T_camera_target <- T_camera_target D). Returns the moved stream and the part of it
    from `at` on, as files."""
    import numpy as np
    import axxb
    a = np.radians(5.0)
    D = axxb.from_rvec([0.02 / 3, -0.04 / 3, 0.04 / 3], [0.6 * a, 0.0, 0.8 * a])
    header, data = [], []
    for line in Path(path).read_text().splitlines():
        (header if line.startswith("#") or not line.strip() else data).append(line)
    out = []
    for k, line in enumerate(data):
        f = line.split()
        if k >= at:
            T = axxb.from_quat([float(x) for x in f[8:11]], [float(x) for x in f[11:15]])
            T = D @ T if move == "camera" else T @ D
            t, q = axxb.to_quat(T)
            f[8:15] = [repr(float(x)) for x in list(t) + list(q)]
        out.append(" ".join(f))
    whole, after = tmp / "real.txt", tmp / "real-after.txt"
    whole.write_text("\n".join(header + out) + "\n")
    after.write_text("\n".join(header + out[at:]) + "\n")
    return whole, after


def distance(A, B):
    """(deg, mm) between two 4x4 X, or (inf, inf) when either is missing."""
    import numpy as np
    if A is None or B is None:
        return float("inf"), float("inf")
    A, B = np.array(A), np.array(B)
    E = np.linalg.inv(A) @ B
    c = max(-1.0, min(1.0, (np.trace(E[:3, :3]) - 1.0) / 2.0))
    return float(np.degrees(np.arccos(c))), float(1000 * np.linalg.norm(A[:3, 3] - B[:3, 3]))


def real_rows(a, tmp):
    """The real streams of 100 samples or more (the watch needs 50 accepted before a
    change), moved at their middle line."""
    rows = []
    for path in sorted(Path(a.real).glob("*.txt")):
        data = [l for l in path.read_text().splitlines() if l.strip() and not l.startswith("#")]
        if len(data) < 100:
            continue
        mount = "eye-to-hand" if "eye-to-hand" in path.read_text()[:2000] else "eye-in-hand"
        at = len(data) // 2
        for move in ("camera", "target"):
            whole, after = moved_real(path, at, move, tmp)
            r = {}
            for name, binary in (("watch", f"{a.build}/axxb"), ("nowatch", a.nowatch),
                                 ("after", f"{a.build}/axxb")):
                p = run([binary, "--mount", mount, str(after if name == "after" else whole)])
                r[name] = (summary(p.stdout), p.stderr)
            s, err = r["watch"]
            m = WARN.search(err)
            ref = r["after"][0]["X"]
            rows.append((path.name, move, len(data), at, s["status"],
                         s["gate"].get("stream_changes", 0), s["gate"].get("x_changes", 0),
                         (int(m.group(1)) - (len(path.read_text().splitlines()) - len(data)) - 1
                          - at) if m else None,
                         distance(s["X"], ref), r["nowatch"][0]["status"],
                         distance(r["nowatch"][0]["X"], ref)))
    return rows


def med(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--build", default="build")
    ap.add_argument("--nowatch", default="build/bench/axxb-nowatch")
    ap.add_argument("--real", default="../shared/data/real",
                    help="folder of real pose streams (skipped when absent)")
    a = ap.parse_args()
    print("# When the stream changes: the fused mode's change watch\n")
    version = run([f"{a.build}/axxb", "--version"]).stdout.split("\n")[0].strip()
    print(f"Written by `make bench-change` (bench/change_bench.py) with {version}, commit "
          f"{source_commit()}, {datetime.date.today().isoformat()}; do not edit.\n")
    print("A camera knocked on its mount, a target moved, a robot base registered anew: "
          "after such a change every motion from a sample before it to one after it "
          "breaks AX = XB, so the outlier gate rejects every new sample. Without the "
          "change watch (`-DAXXB_NO_CHANGE_WATCH`, as the Cortex-M4F builds the library; "
          "column \"no watch\") the statistics kept the old X for good, reported ok "
          "until the rejections outnumbered the samples accepted before the change, and "
          "`inconsistent` after. The watch keeps the last samples the gate rejected by "
          "far (a gate three times as wide would reject them too; or, once 32 in a row "
          "were rejected, most of them by twice the residual test's limits, those: a "
          "shift with no turn, docs/SHIFT.md) while they agree with "
          "one another on the screw test; four in a row that pass three tests among "
          "themselves are a change (include/axxb.h, `axxb_estimate.stream_changes`). The "
          "statistics then start again from them, and the estimate goes back to "
          "`too_few_motions` until they make one; `x_changes` counts the changes whose "
          "samples the old X did not fit (the camera moved).\n")
    print(f"axxb-sim streams, {a.seeds} seeds a row (1000 on): a move of 5 deg and 20 mm "
          "at the middle sample (`--move-at`) of 400 stations, or of 2000 camera-rate "
          "samples (30 a move between stations), with 0 or 20% of the camera poses "
          "random. Columns: streams with exactly one change called (and with more); of those, with the "
          "verdict on X expected (changed for a moved camera, none for a moved target: a 5 deg move of the camera over a short turn can pass for none); "
          "median samples from the move to the call; streams ending ok; median final "
          "error (deg / mm) against the X after the move, with the watch, without it "
          "(inf: not ok at the end, so no X: the median stream of the row had none) and "
          "of a calibrator given the samples after the move alone.\n")
    print("| move | mount | samples | outliers | called | X verdict as expected | samples to the "
          "call | ok at the end | error, watch | error, no watch | error, after the move "
          "alone |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    control = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for move in ("camera", "target", "none"):
            for mount in ("eye-in-hand", "eye-to-hand"):
                for substeps in (1, 30):
                    for outliers in (0.0, 0.2):
                        rs = [one(a.build, a.nowatch, mount, move, substeps, outliers,
                                  1000 + seed, tmp) for seed in range(a.seeds)]
                        w = [r["watch"] for r in rs]
                        if move == "none":
                            control.append((mount, substeps, outliers,
                                            sum(x["changes"] > 0 for x in w),
                                            sum(x["status"] == "ok" for x in w),
                                            med([x["err"][0] for x in w]),
                                            med([x["err"][1] for x in w]),
                                            med([r["nowatch"]["err"][0] for r in rs]),
                                            med([r["nowatch"]["err"][1] for r in rs])))
                            continue
                        called = sum(x["changes"] == 1 for x in w)
                        more = sum(x["changes"] > 1 for x in w)
                        right = sum(x["changes"] == 1 and
                                    x["x_changes"] == (1 if move == "camera" else 0) for x in w)
                        lat = med([x["called_at"] - r["at"] if x["called_at"] is not None
                                   else None for x, r in zip(w, rs)])
                        ok = sum(x["status"] == "ok" for x in w)
                        ok_nw = sum(r["nowatch"]["status"] == "ok" for r in rs)
                        e = (med([x["err"][0] for x in w]), med([x["err"][1] for x in w]))
                        enw = (med([r["nowatch"]["err"][0] for r in rs]),
                               med([r["nowatch"]["err"][1] for r in rs]))
                        eaf = (med([r["after"]["err"][0] for r in rs]),
                               med([r["after"]["err"][1] for r in rs]))
                        print(f"| {move} | {mount} | {'stations' if substeps == 1 else 'camera rate'}"
                              f" | {outliers:.0%} | {called}/{a.seeds}"
                              f"{f' ({more} two or more)' if more else ''} | {right}/{a.seeds} | "
                              f"{lat:.0f} | {ok}/{a.seeds} (no watch {ok_nw}) | "
                              f"{e[0]:.4f} / {e[1]:.3f} | {enw[0]:.4f} / {enw[1]:.3f} | "
                              f"{eaf[0]:.4f} / {eaf[1]:.3f} |")
    print("\nControl: the same streams without a move (errors against their one X). A "
          "change called here is a run of good samples the gate rejected by far, which "
          "the watch restarts the statistics from.\n")
    print("| mount | samples | outliers | changes called | ok at the end | error, watch | "
          "error, no watch |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for mount, substeps, outliers, called, ok, r0, t0, r1, t1 in control:
        print(f"| {mount} | {'stations' if substeps == 1 else 'camera rate'} | {outliers:.0%} | "
              f"{called}/{a.seeds} | {ok}/{a.seeds} | {r0:.4f} / {t0:.3f} | {r1:.4f} / {t1:.3f} |")
    if not Path(a.real).is_dir():
        return 0
    with tempfile.TemporaryDirectory() as d:
        rows = real_rows(a, Path(d))
    print("\nReal streams, moved the same way at their middle sample (the real streams of "
          "100 samples or more: the watch needs 50 in the statistics). No ground truth: "
          "the final X against that of the same calibrator on the moved part alone "
          "(deg / mm).\n")
    print("| file | move | samples | status | changes | x_changes | samples to the call | "
          "X vs the moved part alone | no watch: status | no watch: X vs the moved part |")
    print("|---|---|---:|---|---:|---:|---:|---:|---|---:|")
    for name, move, n, at, st, ch, xc, lat, d, st_nw, d_nw in rows:
        print(f"| {name} | {move} | {n} | {st} | {ch} | {xc} | "
              f"{lat if lat is not None else '-'} | {d[0]:.3f} / {d[1]:.1f} | {st_nw} | "
              f"{d_nw[0]:.3f} / {d_nw[1]:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
