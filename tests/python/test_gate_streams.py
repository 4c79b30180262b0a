"""The fused mode's gate on the benchmark's own streams (bench/fused_streams.py, issue 3).

The outlier streams of docs/FUSED.md, 20 of 200 camera samples replaced by random poses,
seeds 1-50 and both mounts: every run must end with an ok estimate. Two of them (seed 13
eye-in-hand, seed 26 eye-to-hand) have outliers among the first keyframes, which enter
the statistics on each other's votes before the noise scales are trusted. A later sample
tests only four keyframes in the statistics, in turn round the ring; while the turn
moved one place a sample, as the ring grew one keyframe a sample, the same four were
tested every time, the outlier was never voted out, and those two runs ended
`inconsistent`.
"""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import CLI, REPO

sys.path.insert(0, str(REPO / "bench"))
import fused_streams as S  # noqa: E402

import axxb  # noqa: E402

SIM = REPO / "build" / "axxb-sim"


@pytest.mark.parametrize("mount", ["eye-in-hand", "eye-to-hand"])
def test_every_outlier_stream_of_the_benchmark_ends_ok(mount):
    bad = []
    for seed in range(1, 51):
        s = S.with_outliers(S.stream(seed, mount), 0.1)
        est = axxb.calibrate(s["T_bg"], s["T_ct"], mount=mount)
        if est.status != "ok" or est.samples_accepted > len(s["T_bg"]) - len(s["outliers"]):
            bad.append((seed, est.status, est.samples_accepted))
    assert bad == []


@pytest.mark.skipif(not (os.access(CLI, os.X_OK) and os.access(SIM, os.X_OK)),
                    reason="build/axxb and build/axxb-sim are not built (make tools)")
def test_a_poisoned_start_restarts_as_in_the_cli(tmp_path):
    """30% of the camera poses random from the start: the statistics are restarted from
    the keyframe ring (src/calib.c, fused_solve), the estimate ends ok, bit for bit the
    CLI's, and says how often in stats_restarts and its repr."""
    stream = tmp_path / "poisoned.txt"
    with open(stream, "w") as f:
        subprocess.run([str(SIM), "--stations", "300", "--seed", "21", "--outliers", "0.3"],
                       stdout=f, check=True)
    p = subprocess.run([str(CLI), str(stream)], capture_output=True, text=True)
    summary = json.loads(p.stdout.splitlines()[-1])
    e = axxb.calibrate_file(stream)
    assert e.ok and summary["status"] == "ok"
    assert e.stats_restarts == summary["gate"]["stats_restarts"] > 0
    assert f"stats_restarts={e.stats_restarts}" in repr(e)
    X = np.array(summary["X"], dtype=float)
    assert np.array_equal(X.view(np.uint64), e.X.view(np.uint64))
