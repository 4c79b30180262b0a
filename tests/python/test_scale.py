"""Issue 4 through Python: camera input as motions, an unknown camera scale, the chain of
motions across bad samples, and bit-identity with build/axxb's --unknown-scale
--camera-input motions."""
import json
import os
import subprocess

import numpy as np
import pytest

import axxb
from conftest import CLI, REPO
from synthetic import inv, make_data

SIM = REPO / "build" / "axxb-sim"


def camera_motions(T_camera_target):
    """B_k = P_{k-1}^-1 P_k with P = T_camera_target^-1; the first is the identity (ignored)."""
    P = [inv(T) for T in T_camera_target]
    return np.array([np.eye(4)] + [inv(P[k - 1]) @ P[k] for k in range(1, len(P))])


def scaled(T, s):
    T = np.array(T, copy=True)
    T[..., :3, 3] *= s
    return T


@pytest.mark.parametrize("mode", ["fused", "paper", "traditional"])
@pytest.mark.parametrize("scale", [0.1, 1.0, 10.0])
@pytest.mark.parametrize("camera_input", axxb.CAMERA_INPUTS)
def test_noise_free_scale_and_x_are_recovered(rng, mode, scale, camera_input):
    X, A, B = make_data(rng, 40)
    cam = scaled(B, scale)
    if camera_input == "motions":
        cam = camera_motions(cam)
    e = axxb.calibrate(A, cam, mode=mode, unknown_scale=True, camera_input=camera_input)
    assert e.ok, e.status
    assert e.scale == pytest.approx(scale, rel=1e-9)
    np.testing.assert_allclose(e.X, X, atol=1e-9)
    assert e.scale_sigma is not None and e.scale_sigma >= 0
    if camera_input == "motions":
        assert e.chain_restarts == 0


def test_known_scale_leaves_scale_fields_out(rng):
    X, A, B = make_data(rng, 20)
    e = axxb.calibrate(A, B)
    assert e.scale is None and e.scale_sigma is None and e.chain_restarts is None
    assert axxb.DEFAULTS["camera_input"] == "poses" and axxb.DEFAULTS["unknown_scale"] is False


def test_camera_turning_about_its_centre_gives_no_scale(rng):
    """Camera translations all zero: nothing fixes the scale; X's rotation is reported."""
    X, A, B = make_data(rng, 40)
    B = np.array(B, copy=True)
    B[:, :3, 3] = 0.0
    A = np.array([inv(X @ b) for b in B])  # T_base_gripper with the target at the base origin
    e = axxb.calibrate(A, B, unknown_scale=True)
    assert e.status == "no_scale"
    R = e.X[:3, :3]
    assert np.abs(R.T @ X[:3, :3] - np.eye(3)).max() < 1e-9


def test_bad_config_keywords():
    with pytest.raises(axxb.ConfigError, match="camera_input"):
        axxb.Calibrator(camera_input="deltas")
    with pytest.raises(axxb.ConfigError, match="unknown_scale"):
        axxb.Calibrator(unknown_scale=1)


def test_a_refused_motion_breaks_the_chain(rng):
    """The motion after a refused sample starts at a pose never seen: the calibrator
    starts a new chain there; the same happens at chain_break() for a lost sample."""
    X, A, B = make_data(rng, 60, rot_noise=1e-4, trans_noise=1e-4)
    M = camera_motions(scaled(B, 3.0))
    kw = dict(unknown_scale=True, camera_input="motions")
    refused = axxb.Calibrator(**kw)
    lost = axxb.Calibrator(**kw)
    for k in range(60):
        if k == 30:
            with pytest.raises(axxb.InvalidInputError):
                refused.push(A[k], np.full((4, 4), np.nan))
            lost.chain_break()
            continue  # the sample's motion is lost either way
        refused.push(A[k], M[k])
        lost.push(A[k], M[k])
    for c in (refused, lost):
        e = c.estimate
        assert e.ok and e.chain_restarts == 1
        assert e.scale == pytest.approx(3.0, rel=1e-3)
    assert np.array_equal(refused.estimate.X, lost.estimate.X)


@pytest.mark.skipif(not (os.access(CLI, os.X_OK) and os.access(SIM, os.X_OK)),
                    reason="build/axxb and build/axxb-sim are not built (make tools)")
@pytest.mark.parametrize("mode", ["fused", "paper"])
def test_same_x_as_the_cli_with_motions_and_bad_lines(tmp_path, mode):
    stream = tmp_path / "vo.txt"
    with open(stream, "w") as f:
        subprocess.run([str(SIM), "--stations", "150", "--seed", "4", "--scale", "2.5",
                        "--camera-input", "motions"], stdout=f, check=True)
    lines = stream.read_text().splitlines()
    lines.insert(60, "17 not a number")  # a lost line: the chain breaks in both
    stream.write_text("\n".join(lines) + "\n")
    p = subprocess.run([str(CLI), "--mode", mode, "--unknown-scale", "--camera-input",
                        "motions", str(stream)], capture_output=True, text=True)
    summary = json.loads(p.stdout.splitlines()[-1])
    e = axxb.calibrate_file(stream, mode=mode, unknown_scale=True, camera_input="motions",
                            on_bad_line="skip")
    assert summary["status"] == e.status
    if e.ok:
        X = np.array(summary["X"], dtype=float)
        assert np.array_equal(X.view(np.uint64), e.X.view(np.uint64))
        assert summary["scale"] == e.scale
    assert e.chain_restarts == 1
