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
import sys

import pytest

from conftest import REPO

sys.path.insert(0, str(REPO / "bench"))
import fused_streams as S  # noqa: E402

import axxb  # noqa: E402


@pytest.mark.parametrize("mount", ["eye-in-hand", "eye-to-hand"])
def test_every_outlier_stream_of_the_benchmark_ends_ok(mount):
    bad = []
    for seed in range(1, 51):
        s = S.with_outliers(S.stream(seed, mount), 0.1)
        est = axxb.calibrate(s["T_bg"], s["T_ct"], mount=mount)
        if est.status != "ok" or est.samples_accepted > len(s["T_bg"]) - len(s["outliers"]):
            bad.append((seed, est.status, est.samples_accepted))
    assert bad == []
