"""The fused mode's change watch (axxb_estimate.stream_changes) through Python: a stream
whose camera moves on its mount, or whose target moves, halfway through (axxb-sim
--move-at). The Calibrator says so as the CLI does, bit for bit; the batch refinement
of calibrate and calibrate_file takes the samples since the change (segment_start),
whose one X and one Y it fits."""
import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from conftest import CLI, REPO

sys.path.insert(0, str(REPO / "bench"))
import change_bench as cb  # noqa: E402

import axxb  # noqa: E402

SIM = REPO / "build" / "axxb-sim"

pytestmark = pytest.mark.skipif(
    not (os.access(CLI, os.X_OK) and os.access(SIM, os.X_OK)),
    reason="build/axxb and build/axxb-sim are not built (make tools)")


def moved_stream(tmp_path, move, mount="eye-in-hand", seed=5, n=400):
    path = tmp_path / f"{move}-{mount}.txt"
    with open(path, "w") as f:
        subprocess.run([str(SIM), "--stations", str(n), "--seed", str(seed), "--mount", mount,
                        "--move-at", str(n // 2), "--move", move], stdout=f, check=True)
    return path


def reference(path):
    """The X after the move, from the stream's header."""
    for line in open(path):
        if line.startswith("# reference"):
            v = [float(x) for x in line.split(":")[1].split()]
            return axxb.from_quat(v[:3], v[3:])
    raise AssertionError("no reference")



@pytest.mark.parametrize("mount", ["eye-in-hand", "eye-to-hand"])
@pytest.mark.parametrize("move", ["camera", "target"])
def test_a_change_is_called_as_in_the_cli(tmp_path, move, mount):
    path = moved_stream(tmp_path, move, mount)
    p = subprocess.run([str(CLI), str(path)], capture_output=True, text=True)
    summary = json.loads(p.stdout.splitlines()[-1])
    assert "warning: the stream changed" in p.stderr
    with warnings.catch_warnings(record=True) as said:  # as the CLI says it, at its line
        warnings.simplefilter("always")
        e = axxb.calibrate_file(path)
    assert [str(w.message) for w in said] == p.stderr.splitlines()
    assert not [w for w in said if isinstance(w.message, axxb.ChangeWarning)]
    assert e.ok and summary["status"] == "ok"
    assert e.stream_changes == summary["gate"]["stream_changes"] == 1
    assert e.x_changes == summary["gate"]["x_changes"] == (1 if move == "camera" else 0)
    assert e.segment_start == summary["gate"]["segment_start"] > 200
    assert f"stream_changes=1 (x_changes={e.x_changes}" in repr(e)
    X = np.array(summary["X"], dtype=float)
    assert np.array_equal(X.view(np.uint64), e.X.view(np.uint64))
    rot, trans = cb.distance(e.X, reference(path))
    assert rot < 0.05 and trans < 5.0


@pytest.mark.parametrize("move", ["camera", "target"])
def test_a_change_is_a_change_warning(tmp_path, move):
    """push, push_many, calibrate and calibrate_hand_eye say a change (the samples before
    it are in no later estimate: calibrate_hand_eye's X dropped 200 poses silently), once,
    with where the new segment starts and whether X still fits."""
    path = moved_stream(tmp_path, move)
    samples = list(axxb.read_stream(path))
    A = np.array([s.T_base_gripper for s in samples])
    B = np.array([s.T_camera_target for s in samples])
    with pytest.warns(axxb.ChangeWarning) as one_by_one:
        c = axxb.Calibrator()
        for a, b in zip(A, B):
            c.push(a, b)
    changes = [w.message for w in one_by_one if isinstance(w.message, axxb.ChangeWarning)]
    assert len(changes) == 1 and changes[0].segment_start == c.estimate.segment_start > 200
    assert changes[0].x_changed == (move == "camera")
    assert str(changes[0]).startswith(f"the stream changed: the {axxb._lib.AXXB_WATCH_CAP} "
                                      f"samples the gate rejected last (from sample "
                                      f"{c.estimate.segment_start} on)")
    with pytest.warns(axxb.ChangeWarning) as many:
        axxb.Calibrator().push_many(A, B)
    assert [str(w.message) for w in many] == [str(changes[0])]
    cv = ([a[:3, :3] for a in A], [a[:3, 3] for a in A], [b[:3, :3] for b in B],
          [b[:3, 3] for b in B])
    with pytest.warns(axxb.ChangeWarning, match="from sample"):
        axxb.calibrate_hand_eye(*cv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no change before the move: nothing said
        axxb.calibrate(A[:200], B[:200])


def test_no_change_no_counts_but_zero():
    """Before any change the counts are there, and 0 (fused, camera poses); None in the
    modes and inputs that have no watch."""
    c = axxb.Calibrator()
    e = c.estimate
    assert (e.stream_changes, e.x_changes, e.segment_start) == (0, 0, 0)
    motions = axxb.Calibrator(camera_input="motions").estimate
    assert motions.stream_changes is None and motions.segment_start is None
    paper = axxb.Calibrator(mode="paper").estimate
    assert paper.stream_changes is None


def test_batch_refinement_takes_the_samples_since_the_change(tmp_path):
    """calibrate_file(batch_refine=True) refines over the samples from segment_start on
    (with the samples before the move in, its one Y fits neither half), as the CLI's
    --batch does, bit for bit; and calibrate on the same arrays agrees."""
    path = moved_stream(tmp_path, "camera")
    p = subprocess.run([str(CLI), "--batch", str(path)], capture_output=True, text=True)
    summary = json.loads(p.stdout.splitlines()[-1])
    assert summary["batch"]["status"] == "ok"
    with pytest.warns(axxb.StreamWarning, match=":211: warning: the stream changed"):
        e = axxb.calibrate_file(path, batch_refine=True)
    assert e.batch is not None and e.batch.ok
    X = np.array(summary["X"], dtype=float)
    assert np.array_equal(X.view(np.uint64), e.X.view(np.uint64))
    rot, trans = cb.distance(e.X, reference(path))
    assert rot < 0.05 and trans < 5.0
    samples = list(axxb.read_stream(path))
    bg = np.array([s[1] for s in samples])
    ct = np.array([s[2] for s in samples])
    with pytest.warns(axxb.ChangeWarning, match="from sample 201 on"):
        e2 = axxb.calibrate(bg, ct, batch_refine=True)
    assert e2.segment_start == e.segment_start and e2.batch.ok
    assert e2.batch.samples_used == e.batch.samples_used <= len(samples) - e.segment_start + 1
    assert np.allclose(e2.X, e.X, atol=1e-12)


LONG_REAL = ["ethz-prime-sense-2-stream.txt", "ethz-robot-arm-stream.txt"]


@pytest.mark.parametrize("name", LONG_REAL)
@pytest.mark.parametrize("move", ["camera", "target"])
def test_a_real_stream_moved_halfway_is_never_ok_with_the_old_x(tmp_path, name, move):
    """A real camera-rate stream whose camera (or target) is moved 5 deg and 20 mm at its
    middle (bench/change_bench.py's move): whatever the watch makes of it, an ok end is
    within 0.5 deg of what the moved part alone gives. (While an X the four watched
    samples said still held was kept across a change, ethz-prime-sense-2 and
    ethz-robot-arm moved so kept one 5-10 deg off, reported ok for hundreds of samples:
    a review.) ethz-robot-arm, whose halves each determine X, ends ok after a change."""
    from conftest import REAL_DATA
    path = REAL_DATA / name
    if not path.is_file():
        pytest.skip(f"{path} is not here")
    data = [l for l in path.read_text().splitlines() if l.strip() and not l.startswith("#")]
    whole, after = cb.moved_real(path, len(data) // 2, move, tmp_path)
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        e = axxb.calibrate_file(whole)
    changes = [w for w in said if "the stream changed" in str(w.message)]
    assert len(changes) == (e.stream_changes or 0)  # each change said, none else
    ref = axxb.calibrate_file(after)
    if e.ok:
        rot, trans = cb.distance(e.X, ref.X)
        assert rot < 0.5, (rot, trans)
    if name.startswith("ethz-robot-arm"):  # a full X on both halves
        assert e.ok and e.stream_changes == 1
