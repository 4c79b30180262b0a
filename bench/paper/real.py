#!/usr/bin/env python3
"""The real-experiment table of the seed paper (its Fig. 4b): calibrations made and the
consistency |A_i X - X B_i| for each mode of common.MODES.

Sets: 24-station random sequences of axxb-sim (the seed's protocol, seeds 1..10), and each
stream file in ../shared/data/real (the mount from its '# mount:' header; read in place).

Measure. For a run, every calibration X_k it makes (every "estimate" event) is scored on
all consecutive motions (A_i, B_i) of its stream, i = sample i -> i+1: the RMS over i of
the rotation angle of (A_i X_k)^-1 (X_k B_i) (degrees) and of its translation norm (mm;
the norm of the translation column of A_i X_k - X_k B_i). The table gives the mean of
these over the run's calibrations ("average RMS"), averaged over the 10 simulated runs,
and the same for the run's last estimate. The same motions score every mode.

  real.py [--quick]     writes WORK/real.json
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common as C  # noqa: E402

SIM_STATIONS = 24
SIM_SEEDS = list(range(1, 11))


def score(stream, mode):
    mount, X_true, T_bg, T_ct = C.read_stream(stream)
    A, B = C.consecutive_motions(mount, T_bg, T_ct)
    est, summ = C.run_axxb(stream, mode)
    out = {"mount": mount, "samples": int(len(T_bg)), "motions": int(len(A)),
           "calibrations": len(est), "status": summ["status"] if summ else None,
           "rejected": summ.get("motions_rejected") if summ else None,
           "search_restarts": summ.get("search_restarts") if summ else None}
    if not est:
        return out
    Xs = np.array([e["X"] for e in est])
    rr, rt = C.residuals(Xs, A, B)
    rms_r = np.degrees(np.sqrt(np.mean(rr * rr, axis=1)))
    rms_t = 1e3 * np.sqrt(np.mean(rt * rt, axis=1))
    out.update(avg_rms_rot_deg=float(rms_r.mean()), avg_rms_trans_mm=float(rms_t.mean()),
               last_rms_rot_deg=float(rms_r[-1]), last_rms_trans_mm=float(rms_t[-1]))
    if X_true is not None:
        er, et = C.errors_against(est, X_true)
        out.update(rms_err_rot_fro=C.rms(er), rms_err_trans_rel=C.rms(et))
    return out


def mean_of(rows, key):
    v = [r[key] for r in rows if key in r]
    return float(np.mean(v)) if v else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.parse_args()
    res = {"sim": {"stations": SIM_STATIONS, "seeds": SIM_SEEDS, "modes": {}}, "files": []}
    for mode in C.MODES:
        rows = [score(C.sim_stream(s, SIM_STATIONS), mode) for s in SIM_SEEDS]
        agg = {"calibrations_mean": float(np.mean([r["calibrations"] for r in rows])),
               "runs_without_calibration": sum(r["calibrations"] == 0 for r in rows)}
        for k in ("avg_rms_rot_deg", "avg_rms_trans_mm", "last_rms_rot_deg",
                  "last_rms_trans_mm", "rms_err_rot_fro", "rms_err_trans_rel"):
            agg[k] = mean_of(rows, k)
        agg["runs"] = rows
        res["sim"]["modes"][mode] = agg
    files = sorted(C.REAL_DATA.glob("*.txt")) if C.REAL_DATA.is_dir() else []
    for f in files:
        entry = {"file": f.name, "modes": {}}
        for mode in C.MODES:
            entry["modes"][mode] = score(f, mode)
        res["files"].append(entry)
    res["real_data_dir"] = str(C.REAL_DATA)
    C.write_json("real.json", res)
    print(f"real: 24-station sim x {len(SIM_SEEDS)} seeds and {len(files)} files of "
          f"{C.REAL_DATA}")


if __name__ == "__main__":
    main()
