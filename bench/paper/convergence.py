#!/usr/bin/env python3
"""The convergence figure: for one long stream (axxb-sim, 2000 stations, seed 1), the
error of the fused estimate against the true X and its reported 1-sigma, against the
sample index, with every accepted and rejected motion marked; and, since that stream's
final error in sigmas is one draw, the same at the end of the streams of seeds 1-50.

It needs an estimator that reports a 1-sigma: the first mode of common.SIGMA_MODES that
is also in common.MODES ("fused", once it exists). Until then it writes
WORK/convergence.json saying the figure is pending, and draws nothing. --mode MODE draws
it for any mode now (without the sigma curves when the mode reports none), into
WORK/figures/, for developing this script.

It pushes the samples through the Python package (axxb.Calibrator, in .venv) rather than
the CLI, because the figure needs each sample's outcome (accepted, rejected and why),
which the CLI's JSON Lines do not carry. The Estimate fields used for the 1-sigma are
sigma_rot_deg and sigma_trans_m (python/axxb/_core.py reserves them for the fused mode).
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common as C  # noqa: E402

STATIONS = 2000
SEED = 1
# One stream's final error against its sigma is one draw: the coverage over seeds of the
# same protocol says whether the sigma is calibrated at this length.
COVERAGE_SEEDS = range(1, 51)


def trace(mode, stream):
    import axxb
    mount, X, T_bg, T_ct = C.read_stream(stream)
    cal = axxb.Calibrator(mount=mount, mode=mode)
    rows = []

    def scored(row, est):
        if est.ok:
            R, t = est.X[:3, :3], est.X[:3, 3]
            row["err_rot_deg"] = float(np.degrees(C.rot_angle(R.T @ X[:3, :3])))
            row["err_trans_mm"] = float(1e3 * np.linalg.norm(t - X[:3, 3]))
            row["sigma_rot_deg"] = est.sigma_rot_deg
            row["sigma_trans_mm"] = None if est.sigma_trans_m is None else 1e3 * est.sigma_trans_m
        return row

    for k, (a, b) in enumerate(zip(T_bg, T_ct), start=1):
        cal.push(a, b)
        # the estimate as an online user reads it (fused mode defers its solves)
        rows.append(scored({"sample": k, "outcome": cal.last_outcome}, cal.estimate))
    # the end of the stream: what the deferred solves left out counts now
    rows[-1] = scored(rows[-1], cal.refresh())
    return rows


def coverage(mode):
    """The final estimate's error in sigmas on each of COVERAGE_SEEDS' streams."""
    import axxb
    ratios = []
    for seed in COVERAGE_SEEDS:
        mount, X, T_bg, T_ct = C.read_stream(C.sim_stream(seed, STATIONS))
        # the online estimate, as the trace's: calibrate's batch refinement would not be
        est = axxb.calibrate(T_bg, T_ct, mount=mount, mode=mode, batch_refine=False)
        if not est.ok or est.sigma_trans_m is None:
            ratios.append(None)
            continue
        err_rot = np.degrees(C.rot_angle(est.X[:3, :3].T @ X[:3, :3]))
        err_trans = np.linalg.norm(est.X[:3, 3] - X[:3, 3])
        ratios.append((float(err_rot / est.sigma_rot_deg), float(err_trans / est.sigma_trans_m)))
    ok = np.array([r for r in ratios if r is not None], float).reshape(-1, 2)
    return {"seeds": [COVERAGE_SEEDS[0], COVERAGE_SEEDS[-1]], "runs": len(ratios),
            "no_estimate": sum(r is None for r in ratios),
            "within_1": (ok <= 1).mean(0).tolist() if len(ok) else None,
            "within_2": (ok <= 2).mean(0).tolist() if len(ok) else None,
            "rms_ratio": np.sqrt((ok ** 2).mean(0)).tolist() if len(ok) else None,
            "max_ratio": ok.max(0).tolist() if len(ok) else None}


def draw(mode, rows, paper_rows, out_png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 1, figsize=(11, 8.5), sharex=True,
                           gridspec_kw={"height_ratios": [3, 3, 1.4]})
    k = np.array([r["sample"] for r in rows])
    for i, (f, s, unit) in enumerate((("err_rot_deg", "sigma_rot_deg", "deg"),
                                      ("err_trans_mm", "sigma_trans_mm", "mm"))):
        if paper_rows is not None:
            pk = [r["sample"] for r in paper_rows if r["outcome"] == "calibrated"]
            pv = [r[f] for r in paper_rows if r["outcome"] == "calibrated"]
            ax[i].plot(pk, pv, ".", color="0.6", markersize=3,
                       label="paper mode: each calibration's error (for scale)")
        y = np.array([r.get(f, np.nan) for r in rows], float)
        ax[i].plot(k, y, color=C.STYLE[mode]["color"], label=f"{C.LABEL[mode]}: error")
        sg = np.array([np.nan if r.get(s) is None else r[s] for r in rows], float)
        if np.isfinite(sg).any():
            ax[i].plot(k, sg, color="k", linestyle="--", label="reported 1-sigma")
        ax[i].set_yscale("log")
        ax[i].set_ylabel(("rotation" if i == 0 else "translation") + f" error ({unit})")
        ax[i].grid(True, which="both", alpha=0.3)
        ax[i].legend(fontsize=8, loc="upper right")
    groups = [("accepted", ("first_motion", "calibrated", "accumulated"), "C2"),
              ("pending (gate)", ("pending",), "C0"),
              ("rejected: screw test", ("reject_screw",), "C6"),
              ("rejected: residual test", ("reject_residual",), "C7"),
              ("degenerate pair", ("degenerate",), "C1"),
              ("rejected: rotation < beta", ("reject_rotation",), "C3"),
              ("rejected: axis within alpha", ("reject_axis",), "C4"),
              ("rejected: translation > d", ("reject_translation",), "C5")]
    groups = [g for g in groups if any(r["outcome"] in g[1] for r in rows)]
    for j, (name, outs, color) in enumerate(groups):
        kk = [r["sample"] for r in rows if r["outcome"] in outs]
        ax[2].vlines(kk, j, j + 0.8, color=color, linewidth=0.5)
    ax[2].set_yticks([j + 0.4 for j in range(len(groups))], [g[0] for g in groups], fontsize=7)
    ax[2].set_xlabel("sample index (1-based)")
    ax[0].set_title(f"Convergence on one stream (axxb-sim, {STATIONS} stations, seed {SEED}, "
                    "noise 0.1 % / 1 %): error against the true X", fontsize=10)
    fig.tight_layout()
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--mode", default=None, help="draw for this mode now (development)")
    args = ap.parse_args()
    mode = args.mode or next((m for m in C.SIGMA_MODES if m in C.MODES), None)
    if mode is None:
        C.write_json("convergence.json", {"pending": True, "needs": C.SIGMA_MODES})
        print(f"convergence: pending (needs a mode of {C.SIGMA_MODES} in common.MODES)")
        return
    stream = C.sim_stream(SEED, STATIONS)
    rows = trace(mode, stream)
    paper_rows = trace("paper", stream) if mode != "paper" and "paper" in C.MODES else None
    out = (C.FIGURES if args.mode is None else C.WORK / "figures") / "convergence.png"
    draw(mode, rows, paper_rows, out)
    last = next((r for r in reversed(rows) if "err_rot_deg" in r), {})
    cover = coverage(mode) if "sigma_rot_deg" in last else None
    counts = {}
    for r in rows:
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
    C.write_json("convergence.json", {"pending": False, "mode": mode, "stations": STATIONS,
                                      "seed": SEED, "final": last, "outcomes": counts,
                                      "coverage": cover,
                                      "figure": str(out.relative_to(C.ROOT))
                                      if out.is_relative_to(C.ROOT) else str(out)})
    print(f"convergence: {mode}, final {last}, over seeds: {cover}")


if __name__ == "__main__":
    main()
