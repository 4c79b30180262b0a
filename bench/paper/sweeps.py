#!/usr/bin/env python3
"""Figures 2 and 3 of the seed paper, and the must-show numbers, on the seed's protocol.

For every seed, one axxb-sim stream of 1000 stations (uniform relative noise 0.1 % on
rotation, 1 % on translation: axxb-sim's defaults); for every threshold setting and every
mode of common.MODES, build/axxb on that stream; per run, the RMS over all calibrations
made (every "estimate" event) of ||R_hat - R||_F and of |t - t_hat| / |t| against the
stream's '# reference' X; then the mean of these per-run RMS values over the seeds.

  sweeps.py [--quick]      writes WORK/sweeps.json, WORK/mustshow.json and
                           docs/figures/fig2_thresholds.png, docs/figures/fig3_alpha_beta.png
"""
from __future__ import annotations

import argparse
import os
import sys
from multiprocessing import Pool

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common as C  # noqa: E402


def sweep_plan(quick):
    step = 15 if quick else 5
    angles = list(range(0, 91, step))
    ds = [0.05, 0.1, 0.2, 0.4, 0.6, 1.0] if quick else \
        [0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
    return {
        "alpha": [(a, C.BETA_DEG, C.D_M) for a in angles],
        "beta": [(C.ALPHA_DEG, b, C.D_M) for b in angles],
        "d": [(C.ALPHA_DEG, C.BETA_DEG, d) for d in ds],
        "alpha=beta": [(a, a, C.D_M) for a in angles],
    }


def one_run(task):
    seed, mode, a, b, d = task
    stream = C.sim_stream(seed)
    X = C.read_reference(stream)
    est, summ = C.run_axxb(stream, mode, a, b, d)
    er, et = C.errors_against(est, X)
    return task, {"rms_rot": C.rms(er), "rms_trans": C.rms(et), "n": len(est),
                  "degenerate": summ.get("degenerate_pairs", 0) if summ else 0}


def key(mode, a, b, d):
    if mode in C.THRESHOLD_FREE:  # one run per stream, at the defaults
        return (mode, C.ALPHA_DEG, C.BETA_DEG, C.D_M)
    return (mode, a, b, d)


def aggregate(runs, seeds, mode, a, b, d):
    k = key(mode, a, b, d)
    rs = [runs[(s,) + k] for s in seeds]
    have = [r for r in rs if r["n"] > 0]
    out = {"seeds_with_calibrations": len(have), "seeds": len(rs),
           "calibrations_mean": float(np.mean([r["n"] for r in rs]))}
    for f in ("rms_rot", "rms_trans"):
        v = np.array([r[f] for r in have])
        out[f] = float(v.mean()) if v.size else None
        out[f + "_sem"] = float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else None
        out[f + "_median_over_seeds"] = float(np.median(v)) if v.size else None
    return out


# ---- the must-show point, looked at closely ----------------------------------------------
def batch_eq7(A, B):
    """Eq. (7) stacked over all motion pairs given, one least-squares solve: vec(Rx)
    projected onto SO(3), then tx re-solved with it fixed (what the library does for a
    pair). An alternative reading of the "traditional method", computed here in numpy."""
    rows, rhs = [], []
    I3, I9 = np.eye(3), np.eye(9)
    for a, b in zip(A, B):
        Ra, ta, Rb, tb = a[:3, :3], a[:3, 3], b[:3, :3], b[:3, 3]
        rows.append(np.hstack([I9 - np.kron(Ra, Rb), np.zeros((9, 3))]))
        rhs.append(np.zeros(9))
        rows.append(np.hstack([np.kron(I3, tb[None, :]), I3 - Ra]))
        rhs.append(ta)
    z = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    U, _, Vt = np.linalg.svd(z[:9].reshape(3, 3))
    R = U @ np.diag([1, 1, np.linalg.det(U @ Vt)]) @ Vt
    M = np.vstack([I3 - a[:3, :3] for a in A])
    r = np.concatenate([a[:3, 3] - R @ b[:3, 3] for a, b in zip(A, B)])
    return C.tf(R, np.linalg.lstsq(M, r, rcond=None)[0])


def axis_angle_deg(a1, a2):
    """Angle between the rotation axes of two motions, as lines, in [0, 90] deg."""
    def axis(R):
        v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
        n = np.linalg.norm(v)
        return v / n if n > 0 else v
    c = abs(float(np.dot(axis(a1[:3, :3]), axis(a2[:3, :3]))))
    return float(np.degrees(np.arccos(min(1.0, c))))


def motion(Q, P, i, j):
    return C.inv(Q[i]) @ Q[j], C.inv(P[i]) @ P[j]


def mustshow_seed(seed):
    """Everything about one stream at alpha = beta = 30 deg, d = 2 m."""
    stream = C.sim_stream(seed)
    mount, X, T_bg, T_ct = C.read_stream(stream)
    Q = T_bg if mount == "eye-in-hand" else np.array([C.inv(T) for T in T_bg])
    P = np.array([C.inv(T) for T in T_ct])
    A, B = C.consecutive_motions(mount, T_bg, T_ct)
    ang = np.degrees([C.rot_angle(a[:3, :3]) for a in A])  # motion j: sample j -> j+1
    out = {"seed": seed, "consecutive_rotation_deg": ang.tolist(),
           "consecutive_translation_m": [float(np.linalg.norm(a[:3, 3])) for a in A]}
    for mode in C.MODES:
        est, summ = C.run_axxb(stream, mode)
        er, et = C.errors_against(est, X)
        samples = [e["sample"] for e in est]  # 1-based index of the sample that made it
        rec = {"rot": er.tolist(), "trans": et.tolist(), "sample": samples,
               "conditioning": [e.get("pair_conditioning") for e in est],
               "summary": {k: summ.get(k) for k in ("calibrations", "motions_accepted",
                                                    "motions_rejected", "degenerate_pairs",
                                                    "search_restarts")}}
        if mode == "traditional":
            # the pair of a calibration made at 1-based sample s: consecutive motions
            # (s-3 -> s-2) and (s-2 -> s-1) in 0-based samples, motion indices s-3, s-2
            rec["pair_min_rotation_deg"] = [float(min(ang[s - 3], ang[s - 2])) for s in samples]
            rec["pair_axis_angle_deg"] = [axis_angle_deg(A[s - 3], A[s - 2]) for s in samples]
            Xb = batch_eq7(A, B)
            rec["batch_rot"] = float(np.linalg.norm(Xb[:3, :3] - X[:3, :3]))
            rec["batch_trans"] = float(np.linalg.norm(Xb[:3, 3] - X[:3, 3]) /
                                       np.linalg.norm(X[:3, 3]))
        if mode == "paper" and len(samples) >= 2:
            # the selected motions A'' run between the samples of consecutive calibrations
            sel = [motion(Q, P, s0 - 1, s1 - 1) for s0, s1 in zip(samples, samples[1:])]
            Xb = batch_eq7([m[0] for m in sel], [m[1] for m in sel])
            rec["batch_rot"] = float(np.linalg.norm(Xb[:3, :3] - X[:3, :3]))
            rec["batch_trans"] = float(np.linalg.norm(Xb[:3, 3] - X[:3, 3]) /
                                       np.linalg.norm(X[:3, 3]))
            rec["selected_rotation_deg"] = [float(np.degrees(C.rot_angle(m[0][:3, :3])))
                                            for m in sel]
        out[mode] = rec
    return out


def mustshow(seed_results):
    res = {"alpha_deg": C.ALPHA_DEG, "beta_deg": C.BETA_DEG, "d_m": C.D_M,
           "seeds": len(seed_results), "modes": {}}
    for mode in C.MODES:
        recs = [r[mode] for r in seed_results]
        rot = np.concatenate([r["rot"] for r in recs])
        tr = np.concatenate([r["trans"] for r in recs])
        m = {"rms_rot": float(np.mean([C.rms(r["rot"]) for r in recs if r["rot"]])),
             "rms_trans": float(np.mean([C.rms(r["trans"]) for r in recs if r["trans"]])),
             "median_rot": float(np.median(rot)), "median_trans": float(np.median(tr)),
             "p90_rot": float(np.quantile(rot, 0.9)), "p90_trans": float(np.quantile(tr, 0.9)),
             "calibrations_mean": float(np.mean([len(r["rot"]) for r in recs])),
             "degenerate_mean": float(np.mean([r["summary"]["degenerate_pairs"] or 0
                                               for r in recs]))}
        if all("batch_rot" in r for r in recs):
            m["batch_rot_mean"] = float(np.mean([r["batch_rot"] for r in recs]))
            m["batch_trans_mean"] = float(np.mean([r["batch_trans"] for r in recs]))
        if mode == "traditional":
            pm = np.concatenate([r["pair_min_rotation_deg"] for r in recs])
            classes = []
            for lo, hi in ((0, 5), (5, 30), (30, 360)):
                sel = (pm >= lo) & (pm < hi)
                classes.append({"min_rotation_deg": [lo, hi], "share": float(sel.mean()),
                                "rms_rot": C.rms(rot[sel]), "rms_trans": C.rms(tr[sel]),
                                "median_rot": float(np.median(rot[sel])) if sel.any() else None,
                                "median_trans": float(np.median(tr[sel])) if sel.any() else None})
            ax = np.concatenate([r["pair_axis_angle_deg"] for r in recs])
            big = pm >= 30
            for lo, hi in ((0, 10), (10, 30), (30, 91)):
                sel = big & (ax >= lo) & (ax < hi)
                classes.append({"min_rotation_deg": [30, 360], "axis_angle_deg": [lo, hi],
                                "share": float(sel.mean()),
                                "rms_rot": C.rms(rot[sel]), "rms_trans": C.rms(tr[sel]),
                                "median_rot": float(np.median(rot[sel])) if sel.any() else None,
                                "median_trans": float(np.median(tr[sel])) if sel.any() else None})
            m["by_pair_min_rotation"] = classes
            # how much of traditional's mean square error the worst 1 % of pairs carries
            for f, v in (("rot", rot), ("trans", tr)):
                s = np.sort(v * v)[::-1]
                m[f"worst1pct_share_of_sq_{f}"] = float(s[: max(1, len(s) // 100)].sum() / s.sum())
        if mode == "paper":
            sa = np.concatenate([r.get("selected_rotation_deg", []) for r in recs])
            m["selected_rotation_deg_median"] = float(np.median(sa)) if sa.size else None
        res["modes"][mode] = m
    res["search_restarts_max"] = max(r[m]["summary"]["search_restarts"] or 0
                                     for r in seed_results for m in C.MODES)
    ang = np.concatenate([r["consecutive_rotation_deg"] for r in seed_results])
    tr = np.concatenate([r["consecutive_translation_m"] for r in seed_results])
    res["stream"] = {"consecutive_rotation_below_5deg": float((ang < 5).mean()),
                     "consecutive_rotation_median_deg": float(np.median(ang)),
                     "consecutive_translation_p50_m": float(np.median(tr)),
                     "consecutive_translation_p99_m": float(np.quantile(tr, 0.99)),
                     "consecutive_translation_max_m": float(tr.max())}
    if "paper" in res["modes"] and "traditional" in res["modes"]:
        p, t = res["modes"]["paper"], res["modes"]["traditional"]
        res["ratio_rot"] = p["rms_rot"] / t["rms_rot"]
        res["ratio_trans"] = p["rms_trans"] / t["rms_trans"]
        res["ratio_median_rot"] = p["median_rot"] / t["median_rot"]
        res["ratio_median_trans"] = p["median_trans"] / t["median_trans"]
    return res


# ---- figures -----------------------------------------------------------------------------
XLABEL = {"alpha": "alpha: least angle between axes of selected motions (deg)",
          "beta": "beta: least rotation angle of a motion (deg)",
          "d": "d: largest robot translation of a motion (m)",
          "alpha=beta": "alpha = beta (deg)"}
FIXED = {"alpha": f"beta = {C.BETA_DEG:g} deg, d = {C.D_M:g} m",
         "beta": f"alpha = {C.ALPHA_DEG:g} deg, d = {C.D_M:g} m",
         "d": f"alpha = beta = {C.ALPHA_DEG:g} deg",
         "alpha=beta": f"d = {C.D_M:g} m"}


def draw(ax_col, name, curves, nseeds):
    import matplotlib.ticker as mt
    xs_by_mode = {}
    for mode in C.MODES:
        pts = curves[name][mode]
        x = np.array([p["x"] for p in pts], float)
        xs_by_mode[mode] = x
        for row, f in enumerate(("rms_rot", "rms_trans")):
            y = np.array([np.nan if p[f] is None else p[f] for p in pts], float)
            e = np.array([np.nan if p[f + "_sem"] is None else p[f + "_sem"] for p in pts])
            lbl = C.LABEL[mode]
            ax_col[row].plot(x, y, label=lbl, **C.STYLE[mode])
            if mode not in C.THRESHOLD_FREE:
                ax_col[row].fill_between(x, np.maximum(y - e, 0.2 * y), y + e,
                                         color=C.STYLE[mode]["color"],
                                         alpha=0.2, linewidth=0)
            partial = [(xi, yi) for xi, yi, p in zip(x, y, pts)
                       if 0 < p["seeds_with_calibrations"] < p["seeds"]]
            if partial:
                ax_col[row].plot(*zip(*partial), linestyle="none", marker="o", mfc="white",
                                 color=C.STYLE[mode]["color"], markersize=6)
        ax_col[2].plot(x, [p["calibrations_mean"] or np.nan for p in pts], **C.STYLE[mode])
        for xi, p in zip(x, pts):
            if p["seeds_with_calibrations"] == 0:
                for ax in ax_col:
                    ax.axvline(xi, color=C.STYLE[mode]["color"], linestyle=":", alpha=0.6)
                ax_col[2].text(xi, 0.5, " no calibration ", rotation=90, ha="right",
                               va="center", fontsize=7, transform=ax_col[2].get_xaxis_transform(),
                               color=C.STYLE[mode]["color"])
    ax_col[0].set_title(f"against {name}  ({FIXED[name]})", fontsize=9)
    ax_col[0].set_ylabel("RMS ||R_hat - R||_F")
    ax_col[1].set_ylabel("RMS |t - t_hat| / |t|")
    ax_col[2].set_ylabel("calibrations per run")
    ax_col[2].set_xlabel(XLABEL[name], fontsize=9)
    for ax in ax_col:
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.yaxis.set_major_locator(mt.LogLocator(numticks=8))


def figures(curves, nseeds, stamp):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    C.FIGURES.mkdir(parents=True, exist_ok=True)
    note = (f"axxb-sim, {C.STATIONS} stations, noise 0.1 % rotation / 1 % translation; "
            f"mean over {nseeds} seeds of each run's RMS over its calibrations "
            f"(band: +-1 s.e.; open circle: some seeds made no calibration); {stamp}")

    fig, axes = plt.subplots(3, 3, figsize=(15, 10.5), sharex="col")
    for j, name in enumerate(("alpha", "beta", "d")):
        draw(axes[:, j], name, curves, nseeds)
    h, l = axes[0, 0].get_legend_handles_labels()
    fig.suptitle("Fig. 2: calibration error against each threshold, the other two fixed",
                 y=0.995, fontsize=12)
    fig.legend(h, l, loc="upper center", bbox_to_anchor=(0.5, 0.97), ncol=len(l),
               fontsize=10, frameon=False)
    fig.text(0.5, 0.005, note, ha="center", fontsize=8)
    fig.tight_layout(rect=(0, 0.02, 1, 0.93))
    fig.savefig(C.FIGURES / "fig2_thresholds.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(3, 1, figsize=(7, 10.5), sharex=True)
    draw(axes, "alpha=beta", curves, nseeds)
    h, l = axes[0].get_legend_handles_labels()
    fig.suptitle("Fig. 3: error against alpha = beta swept together", y=0.995, fontsize=11)
    fig.legend(h, l, loc="upper center", bbox_to_anchor=(0.5, 0.975), ncol=1, fontsize=9,
               frameon=False)
    fig.text(0.5, 0.005, note.replace("; ", ";\n", 1), ha="center", fontsize=7)
    fig.tight_layout(rect=(0, 0.03, 1, 0.935))
    fig.savefig(C.FIGURES / "fig3_alpha_beta.png", dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--seeds", type=int, default=None)
    args = ap.parse_args()
    nseeds = args.seeds or (4 if args.quick else 50)
    seeds = list(range(1, nseeds + 1))
    plan = sweep_plan(args.quick)
    tasks = set()
    for pts in plan.values():
        for (a, b, d) in pts:
            for mode in C.MODES:
                for s in seeds:
                    k = key(mode, a, b, d)
                    tasks.add((s,) + k)
    for s in seeds:   # streams first, so workers never race on a file
        C.sim_stream(s)
    with Pool(os.cpu_count() or 2) as pool:
        runs = dict(pool.map(one_run, sorted(tasks), chunksize=8))
        ms_seeds = pool.map(mustshow_seed, seeds)
    curves = {}
    for name, pts in plan.items():
        curves[name] = {}
        for mode in C.MODES:
            curves[name][mode] = []
            for (a, b, d) in pts:
                x = {"alpha": a, "beta": b, "d": d, "alpha=beta": a}[name]
                curves[name][mode].append(dict(x=x, alpha=a, beta=b, d=d,
                                               **aggregate(runs, seeds, mode, a, b, d)))
    ms = mustshow(ms_seeds)
    C.write_json("sweeps.json", {"seeds": nseeds, "stations": C.STATIONS, "quick": args.quick,
                                 "runs": len(tasks), "curves": curves})
    C.write_json("mustshow.json", ms)
    figures(curves, nseeds, "quick run" if args.quick else "make bench")
    print(f"sweeps: {len(tasks)} runs of build/axxb over {nseeds} seeds; "
          f"at alpha = beta = 30: rotation ratio {ms.get('ratio_rot', float('nan')):.4f}, "
          f"translation ratio {ms.get('ratio_trans', float('nan')):.5f}")


if __name__ == "__main__":
    main()
