"""calibrate_hand_eye against cv2.calibrateHandEye: same arguments, same results."""
import functools

import numpy as np
import pytest

import axxb
from synthetic import errors, inv, make_data, opencv_inputs, perturb

cv2 = pytest.importorskip("cv2")

METHODS = ["TSAI", "PARK", "HORAUD", "ANDREFF", "DANIILIDIS"]
#: OpenCV's methods that are exact on noise-free data (all five: measured below 1e-14 on
#: these data; each is checked, none is left out).
EXACT_METHODS = METHODS


def cv2_solve(inputs, method):
    return cv2.calibrateHandEye(*inputs, method=getattr(cv2, "CALIB_HAND_EYE_" + method))


@pytest.mark.parametrize("mount", axxb.MOUNTS)
@pytest.mark.parametrize("mode", axxb.MODES)
@pytest.mark.parametrize("seed", range(3))
def test_matches_opencv_noise_free(mount, mode, seed):
    rng = np.random.default_rng(1000 + seed)
    X, A, B = make_data(rng, 20, mount)
    inputs = opencv_inputs(A, B, mount)
    R, t = axxb.calibrate_hand_eye(*inputs, mode=mode)
    assert R.shape == (3, 3) and t.shape == (3, 1)
    assert R.dtype == np.float64 and t.dtype == np.float64
    for method in EXACT_METHODS:
        Rc, tc = cv2_solve(inputs, method)
        assert np.abs(R - Rc).max() < 1e-9, method
        assert np.abs(t - tc).max() < 1e-9, method
    # and both are X (cam2gripper eye-in-hand; cam2base eye-to-hand)
    assert np.abs(R - X[:3, :3]).max() < 1e-12
    assert np.abs(t.ravel() - X[:3, 3]).max() < 1e-12


def test_eye_to_hand_the_opencv_way_and_the_axxb_way(rng):
    """OpenCV's eye-to-hand recipe: pass base2gripper as gripper2base, get cam2base. The
    same inputs with mount="eye-to-hand" give the same cam2base, and so does
    axxb.calibrate on the true frames (T_base_gripper, mount="eye-to-hand")."""
    X, A, B = make_data(rng, 20, "eye-to-hand")
    inputs = opencv_inputs(A, B, "eye-to-hand")  # base2gripper in the gripper2base slot
    R_cv, t_cv = cv2_solve(inputs, "PARK")
    R1, t1 = axxb.calibrate_hand_eye(*inputs)
    R2, t2 = axxb.calibrate_hand_eye(*inputs, mount="eye-to-hand")
    est = axxb.calibrate(A, B, mount="eye-to-hand")
    for R, t in ((R1, t1), (R2, t2), (est.rotation, est.translation[:, None])):
        assert np.abs(R - R_cv).max() < 1e-9
        assert np.abs(t - t_cv).max() < 1e-9
        assert np.abs(R - X[:3, :3]).max() < 1e-12
        assert np.abs(t.ravel() - X[:3, 3]).max() < 1e-12
    # Feeding the true T_base_gripper without the recipe is a different (wrong) problem,
    # in OpenCV and in axxb alike: the two still agree with each other.
    naive = ([a[:3, :3] for a in A], [a[:3, 3] for a in A], inputs[2], inputs[3])
    Rn, tn = cv2_solve(naive, "PARK")
    assert np.abs(Rn - X[:3, :3]).max() > 1e-3


def test_argument_forms(rng):
    X, A, B = make_data(rng, 15)
    Rg, tg, Rc, tc = opencv_inputs(A, B, "eye-in-hand")
    ref = axxb.calibrate_hand_eye(Rg, tg, Rc, tc)
    rv_g = [cv2.Rodrigues(R)[0] for R in Rg]  # 3x1 rotation vectors
    rv_c = [cv2.Rodrigues(R)[0] for R in Rc]
    forms = [
        (np.array(Rg), np.array(tg), np.array(Rc), np.array(tc)),  # (N,3,3), (N,3,1)
        (tuple(Rg), [t.ravel() for t in tg], Rc, [t.ravel() for t in tc]),  # 3-vectors
        (rv_g, tg, rv_c, tc),  # rvecs 3x1
        ([r.ravel() for r in rv_g], tg, np.array([r.ravel() for r in rv_c]), tc),  # (3,)
        ([r.T for r in rv_g], [t.T for t in tg], rv_c, tc),  # 1x3
        ([R.tolist() for R in Rg], [t.tolist() for t in tg], Rc, tc),  # nested lists
    ]
    for i, args in enumerate(forms):
        R, t = axxb.calibrate_hand_eye(*args)
        assert np.abs(R - ref[0]).max() < 1e-12, i
        assert np.abs(t - ref[1]).max() < 1e-12, i
        # and OpenCV takes the same forms and agrees
        Rcv, tcv = cv2.calibrateHandEye(*[[np.asarray(x, dtype=np.float64) for x in a]
                                          for a in args])
        assert np.abs(R - Rcv).max() < 1e-9, i


def test_rvecs_match_cv2_rodrigues(rng):
    """Rotation vectors go through axxb_tf_from_rvec; it agrees with cv2.Rodrigues."""
    for _ in range(50):
        r = rng.normal(size=3) * rng.uniform(0, 3)
        T = axxb.from_rvec([0, 0, 0], r)
        assert np.abs(T[:3, :3] - cv2.Rodrigues(r)[0]).max() < 1e-14


def test_too_few_poses_raises_degenerate(rng):
    X, A, B = make_data(rng, 2)
    with pytest.raises(axxb.DegenerateError) as ei:
        axxb.calibrate_hand_eye(*opencv_inputs(A, B, "eye-in-hand"))
    assert ei.value.status == "too_few_motions"
    assert axxb.strerror(ei.value.code) in str(ei.value)
    assert not isinstance(ei.value, ValueError)


def test_pure_translations_raise_degenerate(rng):
    X, A, B = make_data(rng, 10)
    A = A.copy()
    for i in range(10):
        A[i, :3, :3] = A[0, :3, :3]
        B[i] = inv(X) @ inv(A[i]) @ A[0] @ X @ B[0]
    with pytest.raises(axxb.DegenerateError) as ei:
        axxb.calibrate_hand_eye(*opencv_inputs(A, B, "eye-in-hand"))
    # ten pure translations are too few for the gate to judge: the message says that
    # the robot never turned, not "add poses" (a user would add more translations)
    assert ei.value.status == "too_few_motions"
    assert "no two robot poses differ by gate_beta_deg (10 deg)" in str(ei.value)
    assert "rotate the robot" in str(ei.value)
    # with a turn of a tenth of a degree past it, the hint is the gate's usual one
    A[5, :3, :3] = A[0, :3, :3] @ axxb.from_rvec([0, 0, 0], [0, 0, np.radians(10.1)])[:3, :3]
    B[5] = inv(X) @ inv(A[5]) @ A[0] @ X @ B[0]
    with pytest.raises(axxb.DegenerateError) as ei:
        axxb.calibrate_hand_eye(*opencv_inputs(A, B, "eye-in-hand"))
    assert "no two robot poses" not in str(ei.value)


def test_few_poses_name_the_gate_and_work_without_it(rng):
    """Under ~6 poses the fused gate cannot judge the poses: the error says what to do,
    and gate_sigmas=0 calibrates from them (exact data: OpenCV's X to 1e-9)."""
    X, A, B = make_data(rng, 4)
    inputs = opencv_inputs(A, B, "eye-in-hand")
    with pytest.raises(axxb.DegenerateError, match="gate_sigmas=0"):
        axxb.calibrate_hand_eye(*inputs)
    R, t = axxb.calibrate_hand_eye(*inputs, gate_sigmas=0)
    R_cv, t_cv = cv2_solve(inputs, "PARK")
    assert np.max(np.abs(R - R_cv)) < 1e-9 and np.max(np.abs(t - t_cv)) < 1e-9


def test_method_argument_is_refused():
    with pytest.raises(TypeError, match="no OpenCV method"):
        axxb.calibrate_hand_eye([], [], [], [], method=cv2.CALIB_HAND_EYE_PARK)
    with pytest.raises(TypeError):
        axxb.calibrate_hand_eye([], [], [], [], cv2.CALIB_HAND_EYE_PARK)  # type: ignore


@pytest.mark.parametrize("method", METHODS)
def test_positional_method_is_refused_with_a_pointer_to_mode(rng, method):
    """OpenCV's method as a fifth positional argument: the same TypeError as method=, not
    Python's generic "takes 4 positional arguments", and before the data are read."""
    X, A, B = make_data(rng, 10)
    inputs = opencv_inputs(A, B, "eye-in-hand")
    with pytest.raises(TypeError, match=r"no OpenCV method argument .*fifth positional.*"
                                        r"mode= \('paper', 'traditional', 'fused'\)"):
        axxb.calibrate_hand_eye(*inputs, getattr(cv2, "CALIB_HAND_EYE_" + method))
    with pytest.raises(TypeError, match="no OpenCV method argument"):
        axxb.calibrate_hand_eye([], [], [], [], 0)  # refused before the (empty) data


def _parallel_axes(rng, n=30):
    """n exact samples whose rotations are all about the base z axis."""
    from synthetic import rot_from_rvec, tf

    X, _, _ = make_data(rng, 2)
    target = tf(np.eye(3), [1.0, 0.0, 0.0])
    A = np.array([tf(rot_from_rvec(np.array([0.0, 0.0, 0.3 * i])),
                     [0.5, 0.01 * i, 0.3 + 0.02 * (i % 3)]) for i in range(n)])
    return A, np.array([inv(X) @ inv(a) @ target for a in A])


def _one_joint(rng, n=30):
    """n exact samples of one joint turning alone (the tool turning about the base z
    axis): the turn about the axis stays free."""
    from synthetic import rot_from_rvec, tf

    X, _, _ = make_data(rng, 2)
    target = tf(np.eye(3), [1.0, 0.0, 0.0])
    T0 = tf(rot_from_rvec(np.array([0.2, -0.1, 0.4])), [0.5, 0.1, 0.3])
    A = np.array([tf(rot_from_rvec(np.array([0.0, 0.0, 0.3 * i])), [0.0, 0.0, 0.0]) @ T0
                  for i in range(n)])
    return A, np.array([inv(X) @ inv(a) @ target for a in A])


def _pure_translations(rng, n=30):
    X, A, B = make_data(rng, n)
    target = A[0] @ X @ B[0]
    A = np.array(A, copy=True)
    A[:, :3, :3] = A[0, :3, :3]
    return A, np.array([inv(X) @ inv(a) @ target for a in A])


def _static(rng, n=30):
    """A robot at rest, its poses and the camera's read anew each time (copies, bit for
    bit, would be repeats: one sample, too_few_motions)."""
    X, A, B = make_data(rng, 1)
    return (np.array([perturb(rng, A[0], 1e-7, 1e-7) for _ in range(n)]),
            np.array([perturb(rng, B[0], 1e-7, 1e-7) for _ in range(n)]))


def _turning_about_the_camera_centre(rng, n=30):
    X, A, B = make_data(rng, n)
    B = np.array(B, copy=True)
    B[:, :3, 3] = 0.0
    return np.array([inv(X @ b) for b in B]), B


def _camera_inverted(rng, n=30):
    """T_target_camera given for T_camera_target: the commonest convention slip."""
    X, A, B = make_data(rng, n)
    return A, np.array([inv(b) for b in B])


# Every status an estimate may carry but ok (axxb.h, axxb_estimate.status), with data
# that give it and the keywords that let it through.
DEGENERATE = {
    "too_few_motions": (lambda rng: make_data(rng, 2)[1:], {}),
    "parallel_axes": (_one_joint, {}),
    "no_axis_translation": (_parallel_axes, {}),
    "no_rotation": (_pure_translations, {"gate_sigmas": 0}),
    "no_motion": (_static, {"gate_sigmas": 0}),
    "no_scale": (_turning_about_the_camera_centre, {"unknown_scale": True}),
    "inconsistent": (_camera_inverted, {}),
}


@pytest.mark.parametrize("status", list(DEGENERATE))
def test_every_degenerate_status_raises_degenerate_error(rng, status):
    make, kw = DEGENERATE[status]
    A, B = make(rng)
    assert axxb.calibrate(A, B, **kw).status == status  # the data do what they claim
    with pytest.raises(axxb.DegenerateError) as ei:
        axxb.calibrate_hand_eye(*opencv_inputs(A, B, "eye-in-hand"), **kw)
    e = ei.value
    assert e.status == status and e.code == getattr(axxb._lib, "AXXB_ERR_" + status.upper())
    assert status in str(e) and axxb.strerror(e.code) in str(e)


@pytest.mark.parametrize("mount", axxb.MOUNTS)
def test_camera_translations_in_millimetres_are_inconsistent_unless_the_scale_is_unknown(
        rng, mount):
    """t_target2cam in millimetres against t_gripper2base in metres (a detector's board
    size in mm): the rotations fit, the translations cannot; the error says so and names
    the way out, and unknown_scale=True fits the unit."""
    X, A, B = make_data(rng, 40, mount, rot_noise=1e-3, trans_noise=1e-3)
    B = np.array(B, copy=True)
    B[:, :3, 3] *= 1000.0
    inputs = opencv_inputs(A, B, mount)
    with pytest.raises(axxb.DegenerateError, match="one unit") as ei, \
            pytest.warns(axxb.UnitWarning, match="unknown_scale=True fits it"):
        axxb.calibrate_hand_eye(*inputs, mount=mount)
    assert ei.value.status == "inconsistent"
    with pytest.warns(axxb.UnitWarning, match="unknown_scale=True fits it"):
        est = axxb.calibrate(A, B, mount=mount)
    assert est.status == "inconsistent" and est.sigma_trans_m is None and est.covariance is None
    assert est.residual_rot_rad <= axxb._lib.AXXB_INCONSISTENT_ROT_RAD  # the rotations fit
    assert est.contradiction == "translations" and "contradiction='translations'" in repr(est)
    est = axxb.calibrate(A, B, mount=mount, unknown_scale=True)
    assert est.status == "ok" and abs(est.scale / 1000.0 - 1.0) < 0.02
    R, t = axxb.calibrate_hand_eye(*inputs, mount=mount, unknown_scale=True)
    rot_err, trans_err = errors(R, t, X)
    assert rot_err < 0.01 and trans_err < 0.01


@pytest.mark.parametrize("mount", axxb.MOUNTS)
def test_contradiction_says_which_data_contradict_ax_xb(rng, mount):
    """Rotations no X fits (the wrong mount) and a gate outvoted (camera poses random
    after the first 12: the gate rejects them against the X of those) are told apart;
    an ok estimate, or any other status, has no contradiction. (The translations case
    is the test above.)"""
    X, A, B = make_data(rng, 40, mount, rot_noise=1e-3, trans_noise=1e-3)
    other = "eye-to-hand" if mount == "eye-in-hand" else "eye-in-hand"
    assert axxb.calibrate(A, B, mount=mount).contradiction is None
    est = axxb.calibrate(A, B, mount=other)
    assert est.status == "inconsistent" and est.contradiction == "rotations"
    assert est.residual_rot_rad > axxb._lib.AXXB_INCONSISTENT_ROT_RAD
    # mount= does not change what calibrate_hand_eye is passed: the hint says what does
    with pytest.raises(axxb.DegenerateError, match="no X fits the rotations: for a camera "
                       "fixed beside the robot pass base2gripper .*mount= does not change"):
        axxb.calibrate_hand_eye(*opencv_inputs(A, B, other), mount=other)
    B = np.array(B, copy=True)
    B[12:] = make_data(rng, 28, mount)[2]  # another X, another target: outliers
    est = axxb.calibrate(A, B, mount=mount)
    assert est.status == "inconsistent" and est.contradiction == "outliers"
    rejected = est.rejected_screw + est.rejected_residual
    assert rejected > est.samples_accepted
    with pytest.raises(axxb.DegenerateError, match=f"the outlier gate rejected {rejected} of "
                       f"the poses and accepted {est.samples_accepted}: mostly outliers"):
        axxb.calibrate_hand_eye(*opencv_inputs(A, B, mount), mount=mount)
    assert axxb.calibrate(*_one_joint(rng)).contradiction is None  # parallel_axes


def test_poses_in_millimetres_name_max_translation(rng):
    """Every motion of a recording in millimetres is longer than max_translation (2 m):
    the error names that keyword (its advice was gate_sigmas=0, which turns the outlier
    gate off), and the value it gives works."""
    X, A, B = make_data(rng, 40, rot_noise=1e-3, trans_noise=1e-3)
    A, B = np.array(A), np.array(B)
    A[:, :3, 3] *= 1000.0
    B[:, :3, 3] *= 1000.0
    inputs = opencv_inputs(A, B, "eye-in-hand")
    with pytest.warns(axxb.UnitWarning), pytest.raises(
            axxb.DegenerateError, match=r"too_few_motions \(the robot's positions span .* "
            r"if the poses are in millimetres, pass max_translation=2000\)"):
        axxb.calibrate_hand_eye(*inputs)
    R, t = axxb.calibrate_hand_eye(*inputs, max_translation=2000)
    assert np.linalg.norm(t.ravel() - 1000.0 * X[:3, 3]) < 5.0  # mm


def test_fused_too_few_names_what_fused_reads(rng):
    """Ten poses turning by under 10 degrees: two accepted. The hint names gate_beta_deg
    and gate_sigmas (fused mode's), not alpha_deg/beta_deg (the paper's, ignored here)."""
    X, A, B = make_data(np.random.default_rng(106), 10, max_angle=np.radians(10),
                        rot_noise=5e-4, trans_noise=5e-4)
    with pytest.raises(axxb.DegenerateError) as e:
        axxb.calibrate_hand_eye(*opencv_inputs(A, B, "eye-in-hand"))
    assert "the outlier gate accepted 2 of the poses, too few" in str(e.value)
    assert "gate_beta_deg, 10 deg" in str(e.value) and "alpha_deg" not in str(e.value)


def test_a_robot_that_never_moved_is_said_so(rng):
    """Thirty copies of one pose are repeats: the error says the robot and the camera did
    not move, not that the gate wants gate_sigmas=0 (which would not help)."""
    X, A, B = make_data(rng, 1)
    inputs = opencv_inputs(np.repeat(A, 30, axis=0), np.repeat(B, 30, axis=0), "eye-in-hand")
    with pytest.raises(axxb.DegenerateError, match="29 of the 30 poses repeat the one before"):
        axxb.calibrate_hand_eye(*inputs)


def test_every_c_status_has_its_code():
    """The status table comes from the C library: no status of the enum is missing, and
    every degenerate one maps to DegenerateError."""
    from axxb._errors import error_class, status_code

    ffi, lib = axxb._ffi, axxb._lib
    for name, code in ffi.typeof("axxb_status").relements.items():
        assert status_code(axxb.status_name(code)) == code, name
    for status in DEGENERATE:
        assert error_class(status_code(status)) is axxb.DegenerateError
    with pytest.raises(KeyError):
        status_code("unknown")


def test_three_to_five_poses_need_the_gate_off_and_the_docstring_says_so(rng):
    """The fused gate judges poses against each other from about 6 on: 3-5 exact poses
    raise DegenerateError by default and calibrate with gate_sigmas=0."""
    for n in (3, 4, 5):
        X, A, B = make_data(rng, n)
        inputs = opencv_inputs(A, B, "eye-in-hand")
        with pytest.raises(axxb.DegenerateError, match="gate_sigmas=0"):
            axxb.calibrate_hand_eye(*inputs)
        R, t = axxb.calibrate_hand_eye(*inputs, gate_sigmas=0)
        assert np.abs(R - X[:3, :3]).max() < 1e-9, n
    X, A, B = make_data(rng, 6)
    axxb.calibrate_hand_eye(*opencv_inputs(A, B, "eye-in-hand"))
    doc = " ".join(axxb.calibrate_hand_eye.__doc__.split())
    assert "3 to 5 exact poses" in doc and "gate_sigmas=0" in doc
    for status in DEGENERATE:
        assert status in doc, status


@pytest.mark.parametrize("mount", axxb.MOUNTS)
def test_errors_name_the_cv2_arguments(rng, mount):
    """A bad rotation is reported under the cv2 argument it was passed in, with its index,
    in the message and in .argument / .index; not under axxb's internal pose names."""
    X, A, B = make_data(rng, 8, mount)
    Rg, tg, Rc, tc = opencv_inputs(A, B, mount)
    for which, index in (("R_gripper2base", 0), ("R_target2cam", 5)):
        Rs = [R.copy() for R in (Rg if which == "R_gripper2base" else Rc)]
        Rs[index][0, 1] += 1e-3
        args = (Rs, tg, Rc, tc) if which == "R_gripper2base" else (Rg, tg, Rs, tc)
        with pytest.raises(axxb.InvalidInputError) as ei:
            axxb.calibrate_hand_eye(*args, mount=mount)
        e = ei.value
        assert (e.argument, e.index, e.status) == (which, index, "not_orthonormal")
        assert str(e) == f"{which}[{index}]: rotation block is not orthonormal within tolerance"
    far = [t.copy() for t in tc]
    far[1][2] = 1e101
    with pytest.raises(axxb.InvalidInputError) as ei:
        axxb.calibrate_hand_eye(Rg, tg, Rc, far, mount=mount)
    e = ei.value
    assert (e.argument, e.index, e.status) == ("t_target2cam", 1, "too_large")
    assert str(e) == "t_target2cam[1]: " + axxb.strerror(e.code)


def test_a_short_list_is_named_itself(rng):
    X, A, B = make_data(rng, 6)
    Rg, tg, Rc, tc = opencv_inputs(A, B, "eye-in-hand")
    cases = [
        ((Rg[:5], tg, Rc, tc), "R_gripper2base", "R_gripper2base: 5 rotations for 6 "
                                                 "translations in t_gripper2base"),
        ((Rg, tg[:5], Rc, tc), "t_gripper2base", "t_gripper2base: 5 translations for 6 "
                                                 "rotations in R_gripper2base"),
        ((Rg, tg, Rc[:5], tc), "R_target2cam", "R_target2cam: 5 rotations for 6 "
                                               "translations in t_target2cam"),
        ((Rg, tg, Rc, tc[:5]), "t_target2cam", "t_target2cam: 5 translations for 6 "
                                               "rotations in R_target2cam"),
        ((Rg[:5], tg[:5], Rc, tc), "R_gripper2base", "R_gripper2base: 5 robot poses for 6 "
                                                     "camera poses in R_target2cam"),
        ((Rg, tg, Rc[:5], tc[:5]), "R_target2cam", "R_target2cam: 5 camera poses for 6 "
                                                   "robot poses in R_gripper2base"),
    ]
    for args, name, message in cases:
        with pytest.raises(axxb.InvalidInputError) as ei:
            axxb.calibrate_hand_eye(*args)
        assert (ei.value.argument, ei.value.index, str(ei.value)) == (name, None, message)


def test_bad_inputs_name_argument_and_index(rng):
    X, A, B = make_data(rng, 6)
    Rg, tg, Rc, tc = opencv_inputs(A, B, "eye-in-hand")
    bad = list(Rc)
    bad[4] = bad[4].copy()
    bad[4][0, 0] = np.nan
    with pytest.raises(axxb.InvalidInputError) as ei:
        axxb.calibrate_hand_eye(Rg, tg, bad, tc)
    assert (ei.value.argument, ei.value.index, ei.value.status) == ("R_target2cam", 4,
                                                                     "nonfinite")
    with pytest.raises(axxb.InvalidInputError, match="t_gripper2base: 5 translations for 6"):
        axxb.calibrate_hand_eye(Rg, tg[:5], Rc, tc)
    with pytest.raises(axxb.InvalidInputError, match="R_target2cam: 5 camera poses for 6"):
        axxb.calibrate_hand_eye(Rg, tg, Rc[:5], tc[:5])
    with pytest.raises(axxb.InvalidInputError, match=r"R_gripper2base\[1\]"):
        axxb.calibrate_hand_eye([Rg[0], np.eye(2)] + Rg[2:], tg, Rc, tc)
    with pytest.raises(axxb.InvalidInputError, match=r"R_gripper2base\[1\]: expected a 3x3 "
                                                     r"rotation matrix or a rotation vector"):
        axxb.calibrate_hand_eye([Rg[0], np.zeros(4)] + Rg[2:], tg, Rc, tc)
    skew = [R.copy() for R in Rg]
    skew[2][0, 1] += 1e-3
    with pytest.raises(axxb.InvalidInputError) as ei:
        axxb.calibrate_hand_eye(skew, tg, Rc, tc)
    assert (ei.value.argument, ei.value.index, ei.value.status) == ("R_gripper2base", 2,
                                                                     "not_orthonormal")
    with pytest.raises(axxb.InvalidInputError, match="expected real numbers"):
        axxb.calibrate_hand_eye(["abc"] * 6, tg, Rc, tc)


# ---- noisy data -------------------------------------------------------------------------
# Noise of issue 3's protocol: robot 0.001 rad / 1 mm, camera 0.002 rad / 2 mm (per axis,
# Gaussian), 25 poses, 200 seeds a mount. OpenCV's methods use all N(N-1)/2 motion pairs;
# the seed's paper mode reports the solution of the latest selected pair of motions only
# and the traditional mode the latest consecutive pair, so on noise they are several times
# less accurate. Why 200 seeds: the median over 50 moves by 5-15% from one draw of seeds to
# the next (measured: fused's translation median 0.80-0.92 mm over four blocks of 50),
# more than the methods differ, and "best OpenCV" is the lowest of five such medians. On
# the first 50 alone fused was behind OpenCV's best (0.916 against 0.895 mm eye-in-hand;
# 0.0449 against 0.0437 deg and 1.141 against 1.139 mm eye-to-hand) and ahead on the
# other three blocks but for eye-to-hand rotation once; the test prints each block's
# medians.
SEEDS, BLOCK = 200, 50
NOISY_XFAIL = pytest.mark.xfail(
    reason="paper/traditional modes solve from the latest motion pair only (two motions); "
           "OpenCV's batch methods use all pairs (measured: 0.17-0.20 deg / 3.7-5.5 mm "
           "against 0.044 deg / 0.9-1.1 mm).", strict=False)


@functools.lru_cache(maxsize=None)
def _noisy_data(mount):
    data = []
    for seed in range(SEEDS):
        rng = np.random.default_rng(2000 + seed)
        X, A, B = make_data(rng, 25, mount)
        A = np.array([perturb(rng, T, 1e-3, 1e-3) for T in A])
        B = np.array([perturb(rng, T, 2e-3, 2e-3) for T in B])
        data.append((X, opencv_inputs(A, B, mount)))
    return data


@functools.lru_cache(maxsize=None)
def _opencv_errors(mount):
    """{method: [(rotation error, translation error)] per seed}."""
    return {m: np.array([errors(*cv2_solve(inputs, m), X) for X, inputs in _noisy_data(mount)])
            for m in METHODS}


def _best_medians(theirs, rows=slice(None)):
    """min over OpenCV's methods of (median rotation error, median translation error)."""
    return np.min([np.median(v[rows], axis=0) for v in theirs.values()], axis=0)


def _noisy_medians(mode, mount):
    ours = np.array([errors(*axxb.calibrate_hand_eye(*inputs, mount=mount, mode=mode), X)
                     for X, inputs in _noisy_data(mount)])
    theirs = _opencv_errors(mount)
    for b in range(0, SEEDS, BLOCK):
        rows = slice(b, b + BLOCK)
        m, o = np.median(ours[rows], axis=0), _best_medians(theirs, rows)
        print(f"  seeds {b}-{b + BLOCK - 1}: axxb {np.degrees(m[0]):.4f} deg / "
              f"{m[1] * 1e3:.3f} mm, best OpenCV {np.degrees(o[0]):.4f} / {o[1] * 1e3:.3f}")
    return np.median(ours, axis=0), _best_medians(theirs)


@pytest.mark.parametrize("mount", axxb.MOUNTS)
@pytest.mark.parametrize("mode", [pytest.param(m, marks=NOISY_XFAIL if m != "fused" else ())
                                  for m in axxb.MODES])
def test_at_least_as_accurate_as_opencv_on_noise(mode, mount):
    med, best = _noisy_medians(mode, mount)
    print(f"{mode} {mount}, {SEEDS} seeds: axxb median rot {np.degrees(med[0]):.4f} deg, trans "
          f"{med[1] * 1e3:.3f} mm; best OpenCV rot {np.degrees(best[0]):.4f} deg, trans "
          f"{best[1] * 1e3:.3f} mm")
    assert med[0] <= best[0] and med[1] <= best[1]


def test_mixed_rotation_vector_shapes_and_matrices_are_accepted(rng):
    """The review's bug_mixed_rvec_shapes: (3, 1) and (3,) vectors in one list were refused
    as "a rotation vector among rotation matrices"; cv2 takes any mix."""
    X, A, B = make_data(rng, 25)
    Rg, tg, Rt, tt = opencv_inputs(A, B, "eye-in-hand")
    rv = [cv2.Rodrigues(r)[0] for r in Rg]  # (3, 1) each
    ref = axxb.calibrate_hand_eye(rv, tg, Rt, tt)
    shapes = [(3,), (3, 1), (1, 3)]
    mixed = [r.reshape(shapes[i % 3]) for i, r in enumerate(rv)]
    for R_in in (mixed, [Rg[i] if i % 2 else v for i, v in enumerate(mixed)]):
        R, t = axxb.calibrate_hand_eye(R_in, tg, Rt, tt)
        np.testing.assert_allclose(R, ref[0], atol=1e-12)
        np.testing.assert_allclose(t, ref[1], atol=1e-12)
        Rc, tc = cv2.calibrateHandEye(R_in, tg, Rt, tt)
        np.testing.assert_allclose(R, Rc, atol=1e-9)
    bad = list(mixed)
    bad[4] = np.zeros(4)
    with pytest.raises(axxb.InvalidInputError,
                       match=r"R_gripper2base\[4\]: expected a 3x3 rotation matrix or a "
                             r"rotation vector .*got shape \(4,\)") as ei:
        axxb.calibrate_hand_eye(bad, tg, Rt, tt)
    assert (ei.value.argument, ei.value.index) == ("R_gripper2base", 4)
    nan = [Rg[0]] + [r.copy() for r in rv[1:]]
    nan[6][1] = np.nan
    with pytest.raises(axxb.InvalidInputError) as ei:
        axxb.calibrate_hand_eye(nan, tg, Rt, tt)
    assert (ei.value.status, ei.value.argument, ei.value.index) == \
        ("nonfinite", "R_gripper2base", 6)
    # a rotation vector too long to be a rotation: named by the list's own index, in a
    # list of vectors only and in a mix (where the vectors are converted apart)
    for R_in in (rv, [Rg[i] if i % 2 else v for i, v in enumerate(mixed)]):
        long = [r.copy() for r in R_in]
        long[8] = np.array([0.0, 3e6, 0.0])
        with pytest.raises(axxb.InvalidInputError, match=r"^R_gripper2base\[8\]: rotation "
                           r"vector longer than 1e6 rad \(its length is 3e\+06 rad\)$") as ei:
            axxb.calibrate_hand_eye(long, tg, Rt, tt)
        assert (ei.value.status, ei.value.index) == ("long_rotation_vector", 8)


def test_keywords_are_checked_in_the_callers_name(rng, tmp_path):
    """A keyword that is no axxb keyword is a TypeError naming the function called, not
    Calibrator.__init__; cv2's output arguments as None (a cv2 call may pass them so)
    are taken, as arrays for cv2 to fill they are refused."""
    X, A, B = make_data(rng, 10)
    inputs = opencv_inputs(A, B, "eye-in-hand")
    for call, name in ((lambda **k: axxb.calibrate_hand_eye(*inputs, **k), "calibrate_hand_eye"),
                       (lambda **k: axxb.calibrate(A, B, **k), "calibrate"),
                       (lambda **k: axxb.calibrate_file(tmp_path / "none.txt", **k),
                        "calibrate_file")):
        with pytest.raises(TypeError, match=rf"^{name}\(\) got an unexpected keyword argument "
                                            r"'alpha' \(axxb's keywords: mount, mode, "):
            call(alpha=10)
    R, t = axxb.calibrate_hand_eye(*inputs, R_cam2gripper=None, t_cam2gripper=None)
    np.testing.assert_allclose(R, X[:3, :3], atol=1e-9)
    with pytest.raises(TypeError, match="R_cam2gripper= would be an array for cv2 to fill"):
        axxb.calibrate_hand_eye(*inputs, R_cam2gripper=np.eye(3))


def test_translations_as_strings_are_refused(rng):
    """The review's bug_t_strings: translations from an unparsed CSV were parsed."""
    X, A, B = make_data(rng, 10)
    Rg, tg, Rt, tt = opencv_inputs(A, B, "eye-in-hand")
    for ts in ([[repr(float(v)) for v in t.ravel()] for t in tg],
               [t.ravel().astype(object) for t in tg],
               [t.ravel() for t in tg[:-1]] + [["1", "2", "3"]]):
        with pytest.raises(axxb.InvalidInputError, match="expected real numbers") as ei:
            axxb.calibrate_hand_eye(Rg, ts, Rt, tt)
        assert ei.value.argument == "t_gripper2base" and ei.value.index is not None
    with pytest.raises(axxb.InvalidInputError,
                       match=r"t_target2cam\[9\]: expected a 3-vector .*got shape \(\)"):
        axxb.calibrate_hand_eye(Rg, tg, Rt, [t.ravel() for t in tt[:-1]] + [1.0])


def test_empty_lists_are_no_poses_as_empty_arrays_are():
    for R, t in (([], []), (np.zeros((0, 3, 3)), np.zeros((0, 3, 1)))):
        with pytest.raises(axxb.DegenerateError) as ei:
            axxb.calibrate_hand_eye(R, t, R, t)
        assert ei.value.status == "too_few_motions"
    with pytest.raises(axxb.InvalidInputError, match="got NoneType"):
        axxb.calibrate_hand_eye(None, [], [], [])


def test_rounded_rotations_get_a_hint_in_the_cv2_names(rng):
    X, A, B = make_data(rng, 25)
    Rg, tg, Rt, tt = opencv_inputs(A, B, "eye-in-hand")
    r6 = [np.round(r, 6) for r in Rg]
    with pytest.raises(axxb.InvalidInputError, match=r"^R_gripper2base\[\d+\]: .*"
                                                     r"orthonormal_tol=1e-4\)$") as ei:
        axxb.calibrate_hand_eye(r6, tg, Rt, tt)
    assert ei.value.status == "not_orthonormal"
    R, t = axxb.calibrate_hand_eye(r6, tg, Rt, tt, orthonormal_tol=1e-4)
    assert errors(R, t, X)[0] < 1e-5


@pytest.mark.parametrize("n", [10, 300])
def test_largest_turn_is_cheap_and_a_bound(n):
    """The hint's turn, over all pairs of a few poses, over the first and last beyond 256
    (5000 poses took an N^2 matrix of 200 MB before): at least half the true largest."""
    from axxb._opencv import _largest_turn_deg
    angles = np.linspace(-10.0, 10.0, n)  # the largest pair: 20 deg apart
    T = np.array([axxb.from_rvec([0, 0, 0], [0, 0, np.radians(a)]) for a in angles])
    got = _largest_turn_deg(T)
    assert 10.0 - 1e-9 <= got <= 20.0 + 1e-9
    if n <= 256:
        assert abs(got - 20.0) < 1e-6
