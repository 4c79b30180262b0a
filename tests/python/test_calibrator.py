"""Calibrator, Estimate and calibrate(): behaviour, bad data, validation."""
import numpy as np
import pytest

import axxb
from axxb._axxb import lib
from synthetic import inv, make_data, perturb, random_rotation, rot_from_rvec, tf


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


@pytest.mark.parametrize("mount", axxb.MOUNTS)
@pytest.mark.parametrize("mode", axxb.MODES)
def test_noise_free_recovers_X(rng, mount, mode):
    X, A, B = make_data(rng, 20, mount)
    est = axxb.calibrate(A, B, mount=mount, mode=mode)
    assert est.ok and est.status == "ok"
    assert est.mount == mount and est.mode == mode
    np.testing.assert_allclose(est.X, X, atol=1e-12)
    assert est.calibrations >= 1
    assert 1 <= est.sample <= 20
    if mode == "fused":
        # residual scales, floored at sqrt(DBL_EPSILON) to keep the joint weights finite
        # (the translation floor is sqrt(DBL_EPSILON) times the RMS translation)
        assert est.residual_rot_rad < 2e-8 and est.residual_trans_m < 1e-6
        assert est.pair_conditioning == 0
        assert est.covariance.shape == (6, 6) and est.sigma_rot_deg < 1e-5
    else:
        assert est.residual_rot_rad < 1e-12 and est.residual_trans_m < 1e-12
        assert 0 < est.pair_conditioning <= 1
        assert est.covariance is None and est.sigma_rot_deg is None


def test_push_returns_estimate_only_when_calibrated(rng):
    X, A, B = make_data(rng, 15)
    c = axxb.Calibrator(mode="paper")
    outcomes, made = [], 0
    for i, (a, b) in enumerate(zip(A, B)):
        est = c.push(a, b, t=0.5 * i)
        outcomes.append(c.last_outcome)
        r = c.last_result
        assert r is not None and r.sample == i + 1 and r.outcome == c.last_outcome
        if est is None:
            assert not r.calibrated
        else:
            made += 1
            assert r.calibrated and r.outcome == "calibrated"
            assert est.ok and est.sample == i + 1 and est.t == 0.5 * i
            assert est.calibrations == made
            np.testing.assert_allclose(est.X, X, atol=1e-12)
    assert outcomes[0] == "reference"
    assert "first_motion" in outcomes and made >= 1
    assert c.samples == 15
    counts = c.outcome_counts
    assert counts["calibrated"] == made and counts["invalid"] == 0
    assert sum(v for k, v in counts.items() if k != "invalid") == 15


def test_estimate_before_any_calibration_is_a_placeholder():
    c = axxb.Calibrator()
    e = c.estimate
    assert not e.ok and e.status == "too_few_motions"
    np.testing.assert_array_equal(e.X, np.eye(4))
    assert e.sample == 0 and e.calibrations == 0 and e.t is None
    assert c.last_outcome is None and c.last_result is None
    est = axxb.calibrate(np.eye(4)[None], np.eye(4)[None])
    assert est.status == "too_few_motions"


@pytest.mark.parametrize("unknown_scale", [False, True])
def test_sigmas_of_an_exact_three_sample_fit_are_unknown(rng, unknown_scale):
    """Three samples with the gate off fit X exactly: the C library's sigmas and
    covariance diagonal are infinite, the CLI's JSON null; Python said ok with inf."""
    X, A, B = make_data(rng, 4)
    e = axxb.calibrate(A[:3], B[:3], gate_sigmas=0, unknown_scale=unknown_scale)
    assert e.ok and e.samples_accepted == 3
    assert e.sigma_rot_deg is None and e.sigma_trans_m is None and e.covariance is None
    assert e.scale_sigma is None and (e.scale is not None) == unknown_scale
    assert "sigma_rot_deg=None, sigma_trans_m=None" in repr(e)
    four = axxb.calibrate(A, B, gate_sigmas=0, unknown_scale=unknown_scale)  # a residual
    assert np.isfinite(four.covariance).all() and four.sigma_rot_deg >= 0
    assert four.sigma_trans_m >= 0 and (four.scale_sigma is not None) == unknown_scale


def test_estimate_X_is_a_read_only_copy(rng):
    """Estimate is frozen, but its arrays were writable: est.X[0, 0] = 99 changed an
    estimate whose status and sigmas still vouched for it."""
    import copy
    import pickle

    X, A, B = make_data(rng, 12)
    c = axxb.Calibrator()
    c.push_many(A, B)
    e1 = c.estimate
    for name in ("X", "covariance"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(e1, name)[0, 0] = 42.0
    assert c.estimate.X[0, 0] != 42.0 and e1.X.base is not c.estimate.X.base
    for dup in (copy.copy(e1), copy.deepcopy(e1), pickle.loads(pickle.dumps(e1))):
        assert not dup.X.flags.writeable and not dup.covariance.flags.writeable
        assert bits(dup.X).tobytes() == bits(e1.X).tobytes()
    rotation, translation = e1.rotation, e1.translation  # copies to work on
    rotation[0, 0] = translation[0] = 42.0
    assert e1.X[0, 0] != 42.0 and e1.X[0, 3] != 42.0
    refined = axxb.calibrate(*make_data(rng, 60, rot_noise=1e-3, trans_noise=1e-3)[1:])
    assert refined.batch.ok and not refined.X.flags.writeable
    assert not refined.covariance.flags.writeable
    mine = np.eye(4)  # an Estimate made by hand: the caller's array stays its own
    assert axxb.Estimate(X=mine, status="ok", sample=0, calibrations=0, residual_rot_rad=0.0,
                         residual_trans_m=0.0, pair_conditioning=0.0, mount="eye-in-hand",
                         mode="fused").X.flags.writeable is False
    assert mine.flags.writeable


def test_reserved_fields_are_none(rng):
    X, A, B = make_data(rng, 12)
    e = axxb.calibrate(A, B, mode="paper")
    for name in ("covariance", "sigma_rot_deg", "sigma_trans_m", "scale", "scale_sigma",
                 "consistency_rot_deg", "samples_accepted", "rejected_screw"):
        assert getattr(e, name) is None


def test_fused_fields_are_filled(rng):
    X, A, B = make_data(rng, 40, rot_noise=1e-3, trans_noise=1e-3)
    e = axxb.calibrate(A, B)  # fused, the default
    assert e.ok and e.mode == "fused"
    assert e.covariance.shape == (6, 6) and np.allclose(e.covariance, e.covariance.T)
    assert 0 < e.sigma_rot_deg < 1 and 0 < e.sigma_trans_m < 0.01
    assert 0 < e.consistency_rot_deg < 1 and 0 < e.consistency_trans_m < 0.01
    assert 3 <= e.samples_accepted <= 40
    assert e.rejected_screw >= 0 and e.rejected_residual >= 0 and e.pending_dropped >= 0
    assert e.stats_restarts == 0  # clean data never contradict
    off = axxb.calibrate(A, B, gate_sigmas=0, refine=False)
    assert off.ok and off.samples_accepted == 40 and off.rejected_screw == 0


def test_repr_is_readable(rng):
    X, A, B = make_data(rng, 12)
    e = axxb.calibrate(A, B, t=np.arange(12.0), mode="paper")
    s = repr(e)
    assert s.startswith("Estimate(status='ok'") and "X=[[" in s and "calibrations=" in s
    assert "t=" in s and "residual_rot_rad=" in s
    X, A, B = make_data(rng, 40, rot_noise=1e-3, trans_noise=1e-3)
    s = repr(axxb.calibrate(A, B))
    assert "sigma_rot_deg=" in s and "samples_accepted=" in s and "residual_rot_rad" not in s
    assert "Estimate(status='too_few_motions'" in repr(axxb.Calibrator().estimate)
    # a robot at rest: no_motion, with the rotation residual its spread was judged by
    X, A, B = make_data(rng, 1)
    rest = axxb.calibrate([perturb(rng, A[0], 1e-4, 1e-4) for _ in range(30)],
                          [perturb(rng, B[0], 1e-4, 1e-4) for _ in range(30)], gate_sigmas=0)
    assert rest.status == "no_motion" and 0 < rest.residual_rot_rad < 1e-3
    assert f"residual_rot_rad={rest.residual_rot_rad:.3g}" in repr(rest)
    assert repr(axxb.Calibrator()).startswith("Calibrator(mount='eye-in-hand'")


@pytest.mark.parametrize("mode", axxb.MODES)
def test_push_many_equals_single_pushes_bit_for_bit(rng, mode):
    X, A, B = make_data(rng, 40, rot_noise=1e-3, trans_noise=1e-3)
    one = axxb.Calibrator(mode=mode)
    last = None
    for a, b in zip(A, B):
        e = one.push(a, b)
        last = e or last
    many = axxb.Calibrator(mode=mode)
    batch = many.push_many(A[:17], B[:17])
    batch2 = many.push_many(A[17:], B[17:])
    assert (batch2 or batch) is not None
    assert np.array_equal(bits(many.estimate.X), bits(one.estimate.X))
    assert np.array_equal(bits((batch2 or batch).X), bits(last.X))
    assert many.outcome_counts == one.outcome_counts
    assert many.last_result == one.last_result
    est = axxb.calibrate(A, B, mode=mode, batch_refine=False)  # the online estimate
    assert np.array_equal(bits(est.X), bits(one.estimate.X))
    assert est.calibrations == one.estimate.calibrations


def test_push_many_returns_what_push_returned_for_the_last_calibration(rng):
    """After the last calibration, later samples (here outliers, until the gate calls the
    stream inconsistent) change the calibrator's estimate without a calibration: the
    batch returns the calibration's estimate, as the last push() that returned one."""
    X, A, B = make_data(rng, 100, rot_noise=1e-3, trans_noise=1e-3)
    B[30:] = [tf(random_rotation(rng), rng.normal(size=3) * 0.3) for _ in range(70)]
    t = np.arange(100) * 0.5
    one = axxb.Calibrator()
    last = None
    for i, (a, b) in enumerate(zip(A, B)):
        last = one.push(a, b, t=t[i]) or last
    batch = axxb.Calibrator().push_many(A, B, t=t)
    assert last is not None and one.estimate.status != last.status  # the case in point
    assert (batch.status, batch.sample, batch.t) == (last.status, last.sample, last.t)
    assert np.array_equal(bits(batch.X), bits(last.X))
    assert batch.sigma_rot_deg == last.sigma_rot_deg


def test_push_many_time_stamps(rng):
    X, A, B = make_data(rng, 12)
    t = 100.0 + np.arange(12) * 0.25
    c = axxb.Calibrator()
    e = c.push_many(A, B, t=t)
    assert e is not None and e.t == t[e.sample - 1]
    assert c.estimate.t == e.t
    assert axxb.calibrate(A, B, t=t).t == e.t
    with pytest.raises(axxb.InvalidInputError, match="t: expected 12 time stamps"):
        c.push_many(A, B, t=t[:5])


def test_reset_forgets_everything(rng):
    X, A, B = make_data(rng, 12)
    c = axxb.Calibrator(mount="eye-in-hand", orthonormal_tol=1e-5)
    first = c.push_many(A, B)
    c.reset()
    assert c.samples == 0 and c.last_outcome is None and not c.estimate.ok
    assert c.config["orthonormal_tol"] == 1e-5
    again = c.push_many(A, B)
    assert np.array_equal(bits(again.X), bits(first.X))


def _bad_poses():
    good = tf(np.eye(3), [0.1, 0.2, 0.3])
    nan = good.copy()
    nan[1, 2] = np.nan
    inf = good.copy()
    inf[0, 3] = np.inf
    nonrigid = good.copy()
    nonrigid[3, 0] = 1e-3
    zero = good.copy()
    zero[:3, :3] = 0.0
    skew = good.copy()
    skew[0, 1] = 1e-3
    refl = good.copy()
    refl[:3, :3] = np.diag([1.0, 1.0, -1.0])
    far = good.copy()
    far[2, 3] = -1e101  # beyond AXXB_MAX_COORDINATE
    return [("nonfinite", nan), ("nonfinite", inf), ("not_rigid", nonrigid),
            ("zero_rotation", zero), ("not_orthonormal", skew), ("reflection", refl),
            ("too_large", far)]


@pytest.mark.parametrize("status, bad", _bad_poses(), ids=[s for s, _ in _bad_poses()])
@pytest.mark.parametrize("which", ["T_base_gripper", "T_camera_target"])
def test_bad_data_raises_and_changes_nothing(rng, status, bad, which):
    X, A, B = make_data(rng, 20, rot_noise=1e-4, trans_noise=1e-4)
    clean = axxb.Calibrator()
    clean.push_many(A, B)
    c = axxb.Calibrator()
    c.push_many(A[:7], B[:7])
    before = c.estimate
    args = (bad, B[7]) if which == "T_base_gripper" else (A[7], bad)
    with pytest.raises(axxb.InvalidInputError) as ei:
        c.push(*args)
    e = ei.value
    assert isinstance(e, ValueError) and e.status == status and e.argument == which
    code = getattr(lib, "AXXB_ERR_" + status.upper())
    assert axxb.strerror(code) in str(e) and str(e).startswith(which)
    assert c.last_result is None and c.last_outcome is None
    assert c.outcome_counts["invalid"] == 1
    assert np.array_equal(bits(c.estimate.X), bits(before.X))
    c.push_many(A[7:], B[7:])  # the stream goes on as if the bad sample never came
    assert np.array_equal(bits(c.estimate.X), bits(clean.estimate.X))
    assert c.samples == clean.samples == 20


def test_push_many_stops_at_the_bad_sample(rng):
    X, A, B = make_data(rng, 20)
    B2 = B.copy()
    B2[9, :3, :3] = np.diag([1.0, -1.0, 1.0])  # a reflection: only C can tell
    c = axxb.Calibrator()
    with pytest.raises(axxb.InvalidInputError) as ei:
        c.push_many(A, B2)
    e = ei.value
    assert (e.status, e.argument, e.index) == ("reflection", "T_camera_target", 9)
    assert str(e).startswith("T_camera_target[9]: ")
    assert c.samples == 9  # the ones before it went in
    c.push_many(A[10:], B[10:])
    with pytest.raises(axxb.InvalidInputError) as ei:
        axxb.calibrate(A, B2)
    assert ei.value.index == 9


def test_nan_in_a_batch_is_found_before_c(rng):
    X, A, B = make_data(rng, 10)
    A = A.copy()
    A[4, 2, 1] = np.nan
    c = axxb.Calibrator()
    with pytest.raises(axxb.InvalidInputError) as ei:
        c.push_many(A, B)
    e = ei.value
    assert (e.status, e.argument, e.index) == ("nonfinite", "T_base_gripper", 4)
    assert "entry [2][1]" in str(e)
    assert c.samples == 0  # checked whole before anything was pushed


@pytest.mark.parametrize("value, match", [
    (np.eye(3), "expected a 4x4 matrix"),
    (np.eye(4)[None], "expected a 4x4 matrix"),
    (np.eye(4).astype(complex), "expected real numbers"),
    (np.eye(4).astype(bool), "expected real numbers"),
    ([["a"] * 4] * 4, "expected real numbers"),
    ([[1, 2, 3], [4]], "not an array of numbers|expected real numbers"),
    (None, "expected real numbers"),
])
def test_push_validates_shape_and_dtype(value, match):
    c = axxb.Calibrator()
    with pytest.raises(axxb.InvalidInputError, match=match) as ei:
        c.push(value, np.eye(4))
    assert ei.value.argument == "T_base_gripper"
    with pytest.raises(axxb.InvalidInputError) as ei:
        c.push(np.eye(4), value)
    assert ei.value.argument == "T_camera_target"
    assert c.samples == 0


def test_a_bool_among_numbers_in_a_list_is_refused_by_name_and_index(rng):
    """numpy makes [float array, bool array] a float array: the bool, documented as
    refused, went in as 1.0 and 0.0."""
    X, A, B = make_data(rng, 5)
    with_bool = list(A)
    with_bool[2] = np.eye(4, dtype=bool)
    c = axxb.Calibrator()
    for call in (lambda: axxb.calibrate(with_bool, B), lambda: c.push_many(with_bool, B)):
        with pytest.raises(axxb.InvalidInputError,
                           match=r"^T_base_gripper\[2\]: expected real numbers, got bool$") as ei:
            call()
        assert (ei.value.argument, ei.value.index) == ("T_base_gripper", 2)
    mixed = [B[0], B[1], B[2], B[3].tolist(), np.eye(4, dtype=int)]  # numbers alike
    assert axxb.calibrate(A, mixed).sample >= 0
    with pytest.raises(axxb.InvalidInputError, match=r"^t\[3\]: ") as ei:
        c.push_many(A, B, t=[0.0, 1.0, 2.0, True, 4.0])
    assert (ei.value.argument, ei.value.index) == ("t", 3)
    one = A[0].tolist()
    one[1][1] = True
    with pytest.raises(axxb.InvalidInputError, match=r"^T_camera_target\[1\]\[1\]: ") as ei:
        c.push(A[0], one)
    assert (ei.value.argument, ei.value.index) == ("T_camera_target", None)
    with pytest.raises(axxb.InvalidInputError, match=r"^q\[3\]: "):
        axxb.from_quat([0, 0, 0], [0.0, 0.0, 0.0, True])
    assert c.samples == 0


def test_calibrate_hand_eye_refuses_a_bool_rotation_in_a_list():
    R = [np.eye(3)] * 5
    R[1] = np.eye(3, dtype=bool)
    with pytest.raises(axxb.InvalidInputError) as ei:
        axxb.calibrate_hand_eye(R, [np.zeros(3)] * 5, [np.eye(3)] * 5, [np.zeros(3)] * 5)
    assert (ei.value.argument, ei.value.index) == ("R_gripper2base", 1)


def test_push_accepts_lists_ints_float32_and_non_contiguous(rng):
    X, A, B = make_data(rng, 12)
    ref = axxb.Calibrator()
    ref.push_many(A, B)
    c = axxb.Calibrator()
    for a, b in zip(A, B):
        c.push(a.tolist(), np.asfortranarray(b))
    assert np.array_equal(bits(c.estimate.X), bits(ref.estimate.X))
    c2 = axxb.Calibrator()
    c2.push(np.eye(4, dtype=int), np.eye(4, dtype=np.float32))
    assert c2.samples == 1
    big = np.zeros((12, 4, 8))
    big[:, :, ::2] = A
    c3 = axxb.Calibrator()
    c3.push_many(big[:, :, ::2], B)
    assert np.array_equal(bits(c3.estimate.X), bits(ref.estimate.X))


def test_calibrate_validates_batches():
    with pytest.raises(axxb.InvalidInputError, match=r"expected shape \(N, 4, 4\)"):
        axxb.calibrate(np.eye(4), np.eye(4))
    with pytest.raises(axxb.InvalidInputError, match="expected 3 poses, got 2"):
        axxb.calibrate(np.tile(np.eye(4), (3, 1, 1)), np.tile(np.eye(4), (2, 1, 1)))
    e = axxb.calibrate(np.zeros((0, 4, 4)), np.zeros((0, 4, 4)))
    assert e.status == "too_few_motions"


def test_eye_to_hand_frames(rng):
    """Eye-to-hand X is T_base_camera, from the same T_base_gripper/T_camera_target inputs:
    a camera fixed in the base seeing a target on the flange."""
    X, A, B = make_data(rng, 15, "eye-to-hand")
    e = axxb.calibrate(A, B, mount="eye-to-hand")
    np.testing.assert_allclose(e.X, X, atol=1e-12)
    # The same data read as eye-in-hand with inverted robot poses gives the same X.
    e2 = axxb.calibrate(np.array([inv(a) for a in A]), B, mount="eye-in-hand")
    np.testing.assert_allclose(e2.X, X, atol=1e-12)


def test_degenerate_pure_translation_gives_no_estimate(rng):
    """Robot motions with no rotation: nothing passes rule 2, no X; status says so."""
    X, A, B = make_data(rng, 10)
    A = A.copy()
    B = B.copy()
    for i in range(10):
        A[i, :3, :3] = A[0, :3, :3]
        B[i] = inv(X) @ inv(A[i]) @ A[0] @ X @ B[0]
    e = axxb.calibrate(A, B, mode="paper")
    assert not e.ok and e.status == "too_few_motions"
    c = axxb.Calibrator(mode="paper")
    c.push_many(A, B)
    assert c.outcome_counts["reject_rotation"] == 9


def test_degenerate_parallel_axes_traditional(rng):
    """Every motion about the same axis: each pair is degenerate (status degenerate_pair)."""
    from synthetic import rot_from_rvec

    X, _, _ = make_data(rng, 2)
    target = tf(np.eye(3), [1.0, 0.0, 0.0])
    A, B = [], []
    for i in range(8):
        T = tf(rot_from_rvec(np.array([0.0, 0.0, 0.4 * i])), [0.5, 0.01 * i, 0.3])
        A.append(T)
        B.append(inv(X) @ inv(T) @ target)
    c = axxb.Calibrator(mode="traditional")
    c.push_many(np.array(A), np.array(B))
    assert not c.estimate.ok
    assert c.outcome_counts["degenerate"] >= 1
    assert c.last_result.solve_status == "degenerate_pair"


# ---- time stamps: checked before anything is pushed -----------------------------------
BAD_TIMES = ["x", "1.5", b"1", np.nan, np.inf, -np.inf, float("nan"), 10 ** 400, True, [1.0],
             np.array([1.0]), complex(1, 0)]


def _state(c):
    """What a refused push must not change: the outcomes (but "invalid"), the samples,
    the estimate and what the next push will say."""
    e = c.estimate
    counts = {k: v for k, v in c.outcome_counts.items() if k != "invalid"}
    return counts, c.samples, e.status, bits(e.X).tobytes(), e.sample, e.calibrations, e.t


@pytest.mark.parametrize("t", BAD_TIMES, ids=[repr(t)[:16] for t in BAD_TIMES])
@pytest.mark.parametrize("mode", axxb.MODES)
def test_bad_time_stamp_raises_and_changes_nothing(rng, mode, t):
    X, A, B = make_data(rng, 20, "eye-to-hand")
    c = axxb.Calibrator(mount="eye-to-hand", mode=mode)
    c.push_many(A[:7], B[:7], t=np.arange(7.0))
    before = _state(c)
    with pytest.raises(axxb.InvalidInputError) as ei:
        c.push(A[7], B[7], t=t)
    e = ei.value
    assert e.argument == "t" and str(e).startswith("t=")
    if isinstance(t, float) or type(t) is int:  # numbers, but not finite doubles
        assert e.status == "nonfinite" and "time t is not finite" in str(e)
    assert _state(c) == before
    assert c.outcome_counts["invalid"] == 1 and c.last_result is None
    # the stream goes on as if the sample had never been pushed
    for i in range(7, 20):
        c.push(A[i], B[i], t=float(i))
    clean = axxb.Calibrator(mount="eye-to-hand", mode=mode)
    clean.push_many(A, B, t=np.arange(20.0))
    assert np.array_equal(bits(c.refresh().X), bits(clean.refresh().X))
    assert c.estimate.t == clean.estimate.t


def test_bad_time_stamp_of_the_review():
    c = axxb.Calibrator(mount="eye-to-hand")
    c.push(np.eye(4), np.eye(4))
    assert c.outcome_counts["pending"] == 1
    with pytest.raises(axxb.InvalidInputError, match=r"^t='x': expected a real number"):
        c.push(np.eye(4), np.eye(4), t="x")
    assert c.outcome_counts["pending"] == 1 and c.samples == 1


def test_good_time_stamps_of_every_real_type(rng):
    X, A, B = make_data(rng, 12)
    for t in (3, 3.0, np.float32(3.0), np.int64(3), np.float64(3.0), np.array(3.0)):
        c = axxb.Calibrator(mode="traditional")  # calibrates at every motion after the first
        c.push_many(A[:-1], B[:-1])
        e = c.push(A[-1], B[-1], t=t)
        assert e is not None and e.t == 3.0 and type(e.t) is float


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_push_many_and_calibrate_refuse_non_finite_time_stamps(rng, bad):
    X, A, B = make_data(rng, 12)
    t = np.arange(12.0)
    t[5] = bad
    c = axxb.Calibrator()
    with pytest.raises(axxb.InvalidInputError) as ei:
        c.push_many(A, B, t=t)
    e = ei.value
    assert (e.argument, e.index, e.status) == ("t", 5, "nonfinite")
    assert str(e) == f"t[5]={bad!r}: time t is not finite"
    assert c.samples == 0 and not c.estimate.ok  # checked whole before anything was pushed
    with pytest.raises(axxb.InvalidInputError, match=r"^t\[5\]="):
        axxb.calibrate(A, B, t=t)
    with pytest.raises(axxb.InvalidInputError, match="^t: expected real numbers"):
        axxb.calibrate(A, B, t=["x"] * 12)


# ---- partly determined estimates ------------------------------------------------------
def _about_base_z(rng, mount, n=30):
    """Exact samples whose robot rotations all turn about the base z axis."""
    from synthetic import rot_from_rvec

    X, _, _ = make_data(rng, 2, mount)
    other = tf(np.eye(3), [1.0, 0.0, 0.0] if mount == "eye-in-hand" else [0.0, 0.0, 0.1])
    A, B = [], []
    for i in range(n):
        T = tf(rot_from_rvec(np.array([0.0, 0.0, 0.3 * i])), [0.5, 0.01 * i, 0.3 + 0.02 * (i % 3)])
        A.append(T)
        B.append(inv(X) @ (inv(T) if mount == "eye-in-hand" else T) @ other)
    return X, np.array(A), np.array(B)


def _one_joint(rng, mount, n=30):
    """Exact samples of one joint turning alone: the whole tool turns about the base z
    axis, so that the camera's translations are those of that turn too."""
    from synthetic import rot_from_rvec

    X, _, _ = make_data(rng, 2, mount)
    other = tf(np.eye(3), [1.0, 0.0, 0.0] if mount == "eye-in-hand" else [0.0, 0.0, 0.1])
    T0 = tf(rot_from_rvec(np.array([0.2, -0.1, 0.4])), [0.5, 0.1, 0.3])
    A = np.array([tf(rot_from_rvec(np.array([0.0, 0.0, 0.3 * i])), [0.0, 0.0, 0.0]) @ T0
                  for i in range(n)])
    B = np.array([inv(X) @ (inv(T) if mount == "eye-in-hand" else T) @ other for T in A])
    return X, A, B


@pytest.mark.parametrize("mount", axxb.MOUNTS)
def test_planar_motion_determines_all_but_the_translation_along_the_axis(rng, mount):
    """Rotations about one axis with translations across it (a SCARA arm's): the
    translations fix X's turn about the axis, so X is right but for its translation
    along the axis (status no_axis_translation)."""
    X, A, B = _about_base_z(rng, mount)
    e = axxb.calibrate(A, B, mount=mount)
    assert e.status == "no_axis_translation" and not e.ok
    np.testing.assert_allclose(np.abs(e.unobservable_axis), [0.0, 0.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(e.X[:3, :3], X[:3, :3], atol=1e-9)
    d = e.X[:3, 3] - X[:3, 3]
    axis = e.unobservable_axis
    np.testing.assert_allclose(d - np.dot(d, axis) * axis, 0.0, atol=1e-9)


@pytest.mark.parametrize("mount", axxb.MOUNTS)
def test_parallel_axes_carry_the_unobservable_axis_and_the_partial_X(rng, mount):
    X, A, B = _one_joint(rng, mount)
    e = axxb.calibrate(A, B, mount=mount)
    assert e.status == "parallel_axes"
    axis = e.unobservable_axis
    assert isinstance(axis, np.ndarray) and axis.shape == (3,) and axis.dtype == np.float64
    # the robot's axis, base z, in the frame X maps into (the gripper's eye-in-hand)
    z = np.array([0.0, 0.0, 1.0])
    want = A[0][:3, :3].T @ z if mount == "eye-in-hand" else z
    np.testing.assert_allclose(np.abs(axis), np.abs(want), atol=1e-9)
    # and the camera frame's would be another axis: the check above tells the frames apart
    assert np.abs(np.abs(X[:3, :3].T @ axis) - np.abs(axis)).max() > 1e-3
    # X holds the determined part, not the identity placeholder
    assert np.abs(e.X - np.eye(4)).max() > 1e-3
    s = repr(e)
    assert "unobservable_axis=[" in s
    # it is copied out, and None where it does not apply
    # X's rotation maps the camera's axis onto the robot's, as the truth does
    np.testing.assert_allclose(e.X[:3, :3] @ (X[:3, :3].T @ axis), axis, atol=1e-9)
    with pytest.raises(ValueError, match="read-only"):
        axis[:] = 7.0
    assert axxb.Calibrator().estimate.unobservable_axis is None
    X, A, B = make_data(rng, 20, mount)
    ok = axxb.calibrate(A, B, mount=mount)
    assert ok.ok and ok.unobservable_axis is None and "unobservable_axis" not in repr(ok)


def test_estimate_docstring_says_what_X_holds_for_each_status():
    """X is the placeholder only before a calibration: the docstring names every status
    an estimate can carry (axxb.h, axxb_estimate.status) and does not call X the
    identity placeholder for all of them."""
    doc = " ".join(axxb.Estimate.__doc__.split())
    for status in ("too_few_motions", "parallel_axes", "no_axis_translation", "no_rotation",
                   "no_motion", "no_scale", "inconsistent", "unobservable_axis"):
        assert status in doc, status
    assert "X is the identity placeholder." not in doc


def test_push_many_keeps_t_when_it_stops_at_a_bad_sample(rng):
    """The review's bug_pushmany_t: after a batch stopped at a bad sample, the estimate
    (and refresh()) had t None; pushing one by one gives the t of its sample."""
    X, A, B = make_data(rng, 40)
    t = np.arange(40) * 10.0
    bad = A.copy()
    bad[30, :3, :3] *= 1.01  # not orthonormal: only C can tell
    c = axxb.Calibrator(gate_sigmas=0)
    with pytest.raises(axxb.InvalidInputError) as ei:
        c.push_many(bad, B, t=t)
    assert ei.value.index == 30 and c.samples == 30
    one = axxb.Calibrator(gate_sigmas=0)
    for i in range(30):
        one.push(A[i], B[i], t=t[i])
    e = c.estimate
    assert e.sample > 0 and e.t == t[e.sample - 1] == one.estimate.t
    r = c.refresh()
    assert r.t == t[r.sample - 1] == one.refresh().t


def test_partial_statuses_carry_the_t_of_their_sample(rng):
    """no_axis_translation (planar motion) is made at a sample: its t is given."""
    X = tf(random_rotation(rng), rng.uniform(-0.1, 0.1, 3))
    other = tf(random_rotation(rng), [0.8, 0.0, 0.0])
    Ts = [tf(rot_from_rvec(np.array([0.0, 0.0, a])), np.r_[rng.uniform(-0.3, 0.3, 2), 0.5])
          for a in rng.uniform(-2, 2, 30)]
    A = np.array(Ts)
    B = np.array([inv(X) @ inv(T) @ other for T in Ts])
    t = 5.0 + np.arange(30.0)
    e = axxb.calibrate(A, B, t=t)
    assert e.status == "no_axis_translation" and e.sample > 0
    assert e.t == t[e.sample - 1]
    c = axxb.Calibrator()
    for i in range(30):
        c.push(A[i], B[i], t=t[i])
    assert c.refresh().t == e.t


def _continue(c, A, B, t):
    c.push_many(A, B, t=t)
    e = c.refresh()
    return bits(e.X).tobytes(), e.status, e.sample, e.t, c.outcome_counts, c.last_result


@pytest.mark.parametrize("how", ["copy", "deepcopy", "pickle"])
@pytest.mark.parametrize("mode", axxb.MODES)
def test_a_copy_is_independent_and_goes_on_bit_for_bit(rng, how, mode):
    import copy
    import pickle

    X, A, B = make_data(rng, 60, rot_noise=1e-3, trans_noise=1e-3)
    t = np.arange(60.0)
    c = axxb.Calibrator(mode=mode, orthonormal_tol=1e-5)
    c.push_many(A[:25], B[:25], t=t[:25])
    dup = {"copy": copy.copy, "deepcopy": copy.deepcopy,
           "pickle": lambda x: pickle.loads(pickle.dumps(x))}[how](c)
    assert dup._c != c._c and dup.config == c.config
    assert dup.samples == c.samples and dup.outcome_counts == c.outcome_counts
    ref = axxb.Calibrator(mode=mode, orthonormal_tol=1e-5)
    ref.push_many(A[:25], B[:25], t=t[:25])
    expected = _continue(ref, A[25:], B[25:], t[25:])
    assert _continue(dup, A[25:], B[25:], t[25:]) == expected
    dup.reset()  # resetting the copy leaves the original as it was
    assert c.samples == 25
    assert _continue(c, A[25:], B[25:], t[25:]) == expected


class _LabelledCalibrator(axxb.Calibrator):  # module level: pickle finds it by name
    def label(self):
        return f"cell {self.cell}"


@pytest.mark.parametrize("how", ["copy", "deepcopy", "pickle"])
def test_a_subclass_copies_to_itself_with_its_attributes(rng, how):
    """Copies were built as a base Calibrator, and every copy lost the subclass's
    attributes."""
    import copy
    import pickle

    X, A, B = make_data(rng, 12)
    c = _LabelledCalibrator(mode="paper")
    c.cell, c.log = 3, ["started"]
    c.push_many(A, B)
    dup = {"copy": copy.copy, "deepcopy": copy.deepcopy,
           "pickle": lambda x: pickle.loads(pickle.dumps(x))}[how](c)
    assert type(dup) is _LabelledCalibrator and dup.label() == "cell 3"
    assert dup.log == ["started"] and (dup.log is c.log) == (how == "copy")
    assert dup.config == c.config and dup.samples == 12 and dup._c != c._c
    assert bits(dup.estimate.X).tobytes() == bits(c.estimate.X).tobytes()
    c.me = c  # a cycle: deepcopy's memo makes it the copy's own
    deep = copy.deepcopy(c)
    assert deep.me is deep


def test_a_pickle_of_another_build_is_refused():
    state = axxb.Calibrator().__getstate__()
    size, version, ring = state["layout"]
    state["layout"] = (size + 8, version, ring)
    with pytest.raises(ValueError, match=r"another build of axxb.*sizeof\(axxb_calib\)"):
        axxb.Calibrator.__new__(axxb.Calibrator).__setstate__(state)


def test_settings_are_kept_as_python_types():
    c = axxb.Calibrator(mode="paper", alpha_deg=np.float32(20), search_cap=np.int64(5),
                        refine=np.True_, gate_sigmas=4)
    cfg = c.config
    assert cfg["alpha_deg"] == 20.0 and type(cfg["alpha_deg"]) is float
    assert type(cfg["search_cap"]) is int and type(cfg["refine"]) is bool
    assert type(cfg["gate_sigmas"]) is float
    assert "np." not in repr(c)


@pytest.mark.parametrize("c_state", [b"x", b"", None, "text", "short", "magic"])
def test_a_pickle_whose_c_state_is_not_a_calibrators_is_refused(c_state):
    good = axxb.Calibrator().__getstate__()
    state = dict(good)
    state["c"] = {"short": good["c"][:-1], "magic": b"\0" * 4 + good["c"][4:]}.get(
        c_state, c_state)
    with pytest.raises(ValueError, match="not a calibrator's"):
        axxb.Calibrator.__new__(axxb.Calibrator).__setstate__(state)
    # and the state it was cut from is still restored
    axxb.Calibrator.__new__(axxb.Calibrator).__setstate__(good)


def test_repr_shows_the_scale_in_every_mode(rng):
    X, A, B = make_data(rng, 30)
    for mode in axxb.MODES:
        e = axxb.calibrate(A, B, mode=mode, unknown_scale=True)
        assert e.ok and e.scale is not None
        assert f"scale={e.scale:.6g}" in repr(e)
        assert ("scale_sigma=" in repr(e)) == (mode == "fused")


def test_an_empty_list_is_an_empty_batch():
    empty = axxb.calibrate(np.zeros((0, 4, 4)), np.zeros((0, 4, 4)))
    assert axxb.calibrate([], []).status == empty.status == "too_few_motions"
    c = axxb.Calibrator()
    assert c.push_many([], []) is None and c.samples == 0


def test_scalars_and_generators_are_named_as_what_they_are(rng):
    X, A, B = make_data(rng, 3)
    c = axxb.Calibrator()
    with pytest.raises(axxb.InvalidInputError, match=r"t: expected 1 time stamps, got shape \(\)"):
        c.push_many(A[:1], B[:1], t=5.0)  # a scalar is not one time stamp of a batch
    with pytest.raises(axxb.InvalidInputError, match=r"got shape \(\)"):
        c.push(np.float64(1.0), B[0])
    with pytest.raises(axxb.InvalidInputError,
                       match="T_base_gripper: expected real numbers in an array or a "
                             "sequence .*, got generator"):
        axxb.calibrate((a for a in A), B)
    assert c.samples == 0


def test_not_orthonormal_errors_hint_at_orthonormal_tol(rng):
    """Rotations printed to 6 decimals fail the default 1e-6: the error says what to do."""
    X, A, B = make_data(rng, 12)
    rounded = np.round(A, 6)
    with pytest.raises(axxb.InvalidInputError) as ei:
        axxb.calibrate(rounded, B)
    assert ei.value.status == "not_orthonormal"
    assert "over orthonormal_tol=1e-06" in str(ei.value)
    assert str(ei.value).endswith("e.g. orthonormal_tol=1e-4)")
    with pytest.raises(axxb.InvalidInputError, match=r"orthonormal_tol=1e-4\)$"):
        axxb.Calibrator().push(rounded[ei.value.index], B[ei.value.index])
    with pytest.raises(axxb.InvalidInputError, match=r"orthonormal_tol=1e-4\)$"):
        axxb.check_pose(rounded[ei.value.index])
    many = rounded.copy()
    many[0] = A[0]  # the first one passes the Python-side checks; C refuses the next
    with pytest.raises(axxb.InvalidInputError, match=r"orthonormal_tol=1e-4\)$"):
        axxb.Calibrator().push_many(many, B)
    assert axxb.calibrate(rounded, B, orthonormal_tol=1e-4).samples_accepted == 12
    skew = A[5].copy()
    skew[0, 1] += 1e-3  # no rounding: no hint
    with pytest.raises(axxb.InvalidInputError) as ei:
        axxb.Calibrator().push(skew, B[5])
    assert str(ei.value) == "T_base_gripper: rotation block is not orthonormal within tolerance"


@pytest.mark.parametrize("function", [axxb.check_pose, axxb.to_quat, axxb.to_rvec])
def test_pose_functions_take_the_orthonormal_tol_their_hint_names(rng, function):
    """to_quat and to_rvec refused a pose printed to 6 decimals with a hint to pass
    orthonormal_tol=1e-4, a keyword they did not take (TypeError)."""
    import inspect
    import re

    X, A, B = make_data(rng, 12)
    rounded = np.round(A, 6)
    bad = next(T for T in rounded if not _passes_check(T))
    with pytest.raises(axxb.InvalidInputError) as ei:
        function(bad)
    assert ei.value.status == "not_orthonormal" and ei.value.argument == "T"
    keyword, value = re.search(r"e\.g\. (\w+)=([0-9.e-]+)\)$", str(ei.value)).groups()
    parameter = inspect.signature(function).parameters[keyword]
    assert parameter.default == axxb.DEFAULTS[keyword]
    function(bad, **{keyword: float(value)})
    for wrong in (0.2, -1.0, "1e-4", True):
        with pytest.raises(axxb.ConfigError) as ei:
            function(A[0], orthonormal_tol=wrong)
        assert ei.value.argument == "orthonormal_tol"


def _passes_check(T):
    try:
        axxb.check_pose(T)
    except axxb.InvalidInputError:
        return False
    return True


@pytest.mark.parametrize("mount", axxb.MOUNTS)
def test_samples_written_many_times_are_repeats_and_change_nothing(rng, mount):
    """A logger holding its last value while the robot dwells: in fused mode every copy
    is a "repeat", and the estimate is that of the poses without the copies, bit for
    bit (the copies used to make the gate reject every new station)."""
    X, A, B = make_data(rng, 60, mount, rot_noise=1e-3, trans_noise=1e-3)
    once = axxb.calibrate(A, B, mount=mount, batch_refine=False)
    copies = np.repeat(np.arange(len(A)), 10)
    c = axxb.Calibrator(mount=mount)
    c.push_many(A[copies], B[copies])
    again = c.refresh()
    assert once.ok and again.ok
    assert c.outcome_counts["repeat"] == 9 * len(A)
    assert (bits(again.X) == bits(once.X)).all()
    assert (bits(again.covariance) == bits(once.covariance)).all()
    assert again.samples_accepted == once.samples_accepted
    # and calibrate's batch refinement leaves them out as well
    refined, refined_copies = axxb.calibrate(A, B, mount=mount), axxb.calibrate(
        A[copies], B[copies], mount=mount)
    assert refined.batch.ok and refined_copies.batch.ok
    assert refined_copies.batch.samples_repeated == 9 * len(A)
    assert refined_copies.batch.samples_used == refined.batch.samples_used
    assert np.allclose(refined_copies.X, refined.X, rtol=0, atol=1e-7)  # both converged
    assert np.isclose(refined_copies.sigma_trans_m, refined.sigma_trans_m, rtol=1e-3)


def test_a_keyword_the_mode_does_not_read_warns():
    """As the CLI warns on stderr: a keyword off its default that the mode ignores."""
    with pytest.warns(axxb.ConfigWarning) as record:
        axxb.Calibrator(mode="paper", gate_sigmas=5, refine=False)
    assert [str(w.message) for w in record] == [
        "gate_sigmas=5 has no effect in mode='paper'", "refine=False has no effect in mode='paper'"]
    with pytest.warns(axxb.ConfigWarning, match="^alpha_deg=20 has no effect in mode='fused'$"):
        axxb.Calibrator(alpha_deg=20)
    with pytest.warns(axxb.ConfigWarning, match="max_translation=5 .* mode='traditional'"):
        axxb.Calibrator(mode="traditional", max_translation=5, min_conditioning=0.01)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        axxb.Calibrator(mode="paper", alpha_deg=20, max_translation=5)
        axxb.Calibrator(mode="paper", gate_sigmas=axxb.DEFAULTS["gate_sigmas"])


@pytest.mark.parametrize("mount", axxb.MOUNTS)
def test_calibrate_refines_the_online_estimate_over_the_whole_batch(rng, mount):
    """calibrate's default: the online estimate, refined by axxb_refine_batch, with what
    the fit measured; batch_refine=False is the online estimate as a Calibrator ends."""
    X, A, B = make_data(rng, 120, mount, rot_noise=1e-3, trans_noise=1e-3)
    online = axxb.calibrate(A, B, mount=mount, batch_refine=False)
    refined = axxb.calibrate(A, B, mount=mount)
    assert online.batch is None
    assert refined.ok and refined.batch.ok, refined
    assert refined.batch.samples_used == 120 and refined.batch.samples_rejected == 0
    assert refined.batch.trans_m > 0 and refined.batch.robot_rot_deg > 0
    # the online run's counts stay; X and its uncertainty are the fit's
    assert refined.samples_accepted == online.samples_accepted
    assert refined.calibrations == online.calibrations
    assert not np.array_equal(refined.X, online.X)
    assert refined.covariance.shape == (6, 6)
    assert np.isclose(refined.sigma_rot_deg,
                      np.degrees(np.sqrt(np.trace(refined.covariance[:3, :3]))))
    assert "batch: noise robot" in repr(refined)
    # the one-line switch from OpenCV gives the same X
    R, t = axxb.calibrate_hand_eye(
        list(A[:, :3, :3]) if mount == "eye-in-hand" else
        [np.linalg.inv(a)[:3, :3] for a in A],
        list(A[:, :3, 3]) if mount == "eye-in-hand" else [np.linalg.inv(a)[:3, 3] for a in A],
        list(B[:, :3, :3]), list(B[:, :3, 3]), mount=mount)
    assert np.allclose(R, refined.X[:3, :3], atol=1e-9)
    assert np.allclose(t.ravel(), refined.X[:3, 3], atol=1e-9)


def test_batch_refine_applies_to_the_fused_mode_with_camera_poses_only(rng):
    X, A, B = make_data(rng, 60, rot_noise=1e-3, trans_noise=1e-3)
    for kw in ({"mode": "paper"}, {"mode": "traditional"}, {"unknown_scale": True}):
        est = axxb.calibrate(A, B, **kw)  # batch_refine=None: where it applies
        assert est.batch is None, kw
        # asked for where it does not apply: said, not left out without a word
        with pytest.raises(axxb.ConfigError, match="batch_refine=True refines the fused"):
            axxb.calibrate(A, B, batch_refine=True, **kw)
    assert axxb.calibrate(A, B, batch_refine=True).batch.ok
    with pytest.raises(axxb.ConfigError,
                       match="batch_refine='yes': expected True, False or None"):
        axxb.calibrate(A, B, batch_refine="yes")


def test_batch_refine_keeps_the_online_estimate_when_too_few_samples_fit(rng):
    X, A, B = make_data(rng, 40, rot_noise=1e-3, trans_noise=1e-3)
    online = axxb.calibrate(A, B, batch_refine=False)
    est = axxb.calibrate(A, B)
    assert online.ok  # 40 samples: the fit needs 50
    assert est.batch.status == "too_few_motions"
    assert est.batch.samples_used + est.batch.samples_rejected == 40
    assert np.array_equal(bits(est.X), bits(online.X))
