"""The package itself: import, version, defaults, configuration keywords, types."""
import inspect
import math
from pathlib import Path

import numpy as np
import pytest

import axxb
from axxb._axxb import ffi, lib


def test_import_and_version():
    major, minor, patch = (int(x) for x in axxb.__version__.split("."))
    assert (major, minor, patch) == (lib.AXXB_VERSION_MAJOR, lib.AXXB_VERSION_MINOR,
                                     lib.AXXB_VERSION_PATCH)
    for name in axxb.__all__:
        assert hasattr(axxb, name), name


def test_backend_is_named():
    assert axxb.BACKEND in ("lapack", "builtin")


def test_py_typed_marker_and_stub_are_installed():
    pkg = Path(axxb.__file__).parent
    assert (pkg / "py.typed").is_file()
    assert (pkg / "_axxb.pyi").is_file()


def test_public_functions_have_docstrings_and_hints():
    for f in (axxb.calibrate, axxb.calibrate_hand_eye, axxb.read_stream, axxb.calibrate_file,
              axxb.Calibrator.push, axxb.Calibrator.push_many, axxb.from_quat):
        assert f.__doc__ and len(f.__doc__) > 80, f
        assert inspect.signature(f).return_annotation is not inspect.Signature.empty, f


def test_defaults_are_the_c_librarys_bit_for_bit():
    cfg = ffi.new("axxb_config *")
    lib.axxb_config_default(cfg)
    c = axxb.Calibrator()
    mine = c._cfg
    for field in ("mount", "mode", "min_axis_angle_rad", "min_rotation_rad", "max_translation_m",
                  "search_cap", "orthonormal_tol", "min_pair_conditioning"):
        assert getattr(mine, field) == getattr(cfg, field), field
    assert axxb.DEFAULTS["alpha_deg"] == pytest.approx(math.degrees(cfg.min_axis_angle_rad))
    assert axxb.DEFAULTS["beta_deg"] == pytest.approx(math.degrees(cfg.min_rotation_rad))
    assert axxb.DEFAULTS["max_translation"] == cfg.max_translation_m
    # Passing the defaults explicitly, in degrees, gives the same bits.
    c2 = axxb.Calibrator(alpha_deg=axxb.DEFAULTS["alpha_deg"], beta_deg=axxb.DEFAULTS["beta_deg"])
    assert c2._cfg.min_axis_angle_rad == cfg.min_axis_angle_rad
    assert c2._cfg.min_rotation_rad == cfg.min_rotation_rad


def test_degrees_convert_to_radians():
    c = axxb.Calibrator(mode="paper", alpha_deg=45.0, beta_deg=10.0)
    assert c._cfg.min_axis_angle_rad == math.radians(45.0)
    assert c._cfg.min_rotation_rad == math.radians(10.0)


def test_signature_defaults_show_the_values():
    sig = inspect.signature(axxb.Calibrator)
    for name, value in axxb.DEFAULTS.items():
        assert sig.parameters[name].default == value
        assert sig.parameters[name].kind is inspect.Parameter.KEYWORD_ONLY


def test_modes_and_mounts():
    assert axxb.MODES[:2] == ("paper", "traditional")
    assert set(axxb.MOUNTS) == {"eye-in-hand", "eye-to-hand"}
    for mode in axxb.MODES:
        for mount in axxb.MOUNTS:
            c = axxb.Calibrator(mode=mode, mount=mount)
            assert (c.mode, c.mount) == (mode, mount)
            assert c.config["mode"] == mode


def test_keyword_only():
    with pytest.raises(TypeError):
        axxb.Calibrator("eye-in-hand")  # type: ignore[misc]


def test_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError):
        axxb.Calibrator(alpha=30)  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        axxb.calibrate(np.zeros((0, 4, 4)), np.zeros((0, 4, 4)), betadeg=3)


@pytest.mark.parametrize("kw, value", [
    ("alpha_deg", 91.0), ("alpha_deg", -1.0), ("alpha_deg", float("nan")),
    ("beta_deg", 181.0), ("beta_deg", float("inf")),
    ("max_translation", 0.0), ("max_translation", -1.0), ("max_translation", float("nan")),
    ("search_cap", 0),
    ("orthonormal_tol", 0.2), ("orthonormal_tol", -1e-9),
    ("min_conditioning", 0.0), ("min_conditioning", 1.0),
])
def test_out_of_range_config_names_the_keyword(kw, value):
    with pytest.raises(axxb.ConfigError) as ei:
        axxb.Calibrator(**{kw: value})
    e = ei.value
    assert isinstance(e, ValueError) and isinstance(e, axxb.Error)
    assert e.status == "bad_config"
    assert e.argument == kw
    assert kw in str(e)
    assert axxb.strerror(lib.AXXB_ERR_BAD_CONFIG) in str(e)


@pytest.mark.parametrize("kw, value", [
    ("mount", "eye_in_hand"), ("mount", 0), ("mode", "fast"), ("mode", None),
    ("alpha_deg", "30"), ("alpha_deg", True), ("search_cap", 2.5), ("search_cap", -1),
    ("search_cap", 2 ** 40), ("beta_deg", 1j),
])
def test_wrong_type_config(kw, value):
    with pytest.raises(axxb.ConfigError) as ei:
        axxb.Calibrator(**{kw: value})
    assert ei.value.argument == kw
    assert kw in str(ei.value)


def test_numpy_scalars_are_accepted():
    c = axxb.Calibrator(mode="paper", alpha_deg=np.float32(20), search_cap=np.int64(50))
    assert c._cfg.search_cap == 50


def test_status_names_and_sentences_come_from_c():
    assert axxb.status_name(0) == "ok"
    assert axxb.strerror(lib.AXXB_ERR_NONFINITE) == "input contains NaN or infinity"
    assert axxb.status_name(lib.AXXB_ERR_TOO_FEW_MOTIONS) == "too_few_motions"


def test_error_hierarchy():
    assert issubclass(axxb.InvalidInputError, axxb.Error)
    assert issubclass(axxb.InvalidInputError, ValueError)
    assert issubclass(axxb.ConfigError, ValueError)
    assert issubclass(axxb.StreamError, ValueError)
    assert issubclass(axxb.DegenerateError, axxb.Error)
    assert not issubclass(axxb.DegenerateError, ValueError)
    assert issubclass(axxb.SolverError, axxb.Error)


def test_errors_pickle_with_their_attributes():
    import pickle

    e = axxb.InvalidInputError("x[3]: bad", code=lib.AXXB_ERR_NOT_RIGID, argument="x", index=3)
    e2 = pickle.loads(pickle.dumps(e))
    assert type(e2) is axxb.InvalidInputError
    assert (str(e2), e2.status, e2.argument, e2.index) == ("x[3]: bad", "not_rigid", "x", 3)


def test_transform_conversions_round_trip(rng):
    from synthetic import random_rotation, tf

    for _ in range(20):
        T = tf(random_rotation(rng), rng.normal(size=3))
        t, q = axxb.to_quat(T)
        assert q[3] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-15
        np.testing.assert_allclose(axxb.from_quat(t, q), T, atol=1e-15)
        t, r = axxb.to_rvec(T)
        np.testing.assert_allclose(axxb.from_rvec(t, r), T, atol=1e-14)


def test_from_quat_tolerance():
    T = axxb.from_quat([1, 2, 3], [0, 0, 0, 1 + 5e-7])
    np.testing.assert_array_equal(T, axxb.from_quat([1, 2, 3], [0, 0, 0, 1]))
    with pytest.raises(axxb.InvalidInputError) as ei:
        axxb.from_quat([1, 2, 3], [0, 0, 0, 1.01])
    assert ei.value.status == "not_unit_quaternion"
    assert str(ei.value).endswith(axxb.strerror(lib.AXXB_ERR_NOT_UNIT_QUATERNION))
    axxb.from_quat([1, 2, 3], [0, 0, 0, 1.01], quat_tol=0.02)
    with pytest.raises(axxb.InvalidInputError, match="^t: ") as ei:
        axxb.from_quat([1, 2, float("nan")], [0, 0, 0, 1])
    assert ei.value.status == "nonfinite"
    with pytest.raises(axxb.InvalidInputError, match="^q: input contains NaN") as ei:
        axxb.from_quat([1, 2, 3], [0, 0, float("inf"), 1])
    with pytest.raises(axxb.InvalidInputError, match="^rvec: input contains NaN"):
        axxb.from_rvec([1, 2, 3], [0, float("nan"), 0])
    with pytest.raises(axxb.InvalidInputError, match="^t: input contains NaN"):
        axxb.from_rvec([1, float("-inf"), 3], [0, 0, 0])
    # an angle whose rounding modulo 2 pi passes 1e-10 rad is garbage, not a rotation
    for rvec in ([0, 0, 1.0000001e6], [1e300, 1e300, 0]):
        with pytest.raises(axxb.InvalidInputError,
                           match="^rvec: rotation vector longer than 1e6 rad$") as ei:
            axxb.from_rvec([1, 2, 3], rvec)
        assert ei.value.status == "long_rotation_vector"
    turns = 1e5 * 2 * np.pi
    np.testing.assert_allclose(axxb.from_rvec([1, 2, 3], [0, 0, turns + 0.5]),
                               axxb.from_rvec([1, 2, 3], [0, 0, 0.5]), atol=1e-10)
    with pytest.raises(axxb.ConfigError):
        axxb.from_quat([1, 2, 3], [0, 0, 0, 1], quat_tol=-1)
    with pytest.raises(axxb.InvalidInputError):
        axxb.from_quat([1, 2], [0, 0, 0, 1])


@pytest.mark.parametrize("q", [[[0, 0], [0, 1]], [[0], [0], [0], [1]], [[0, 0, 0, 1]],
                               np.eye(2)])
def test_from_quat_takes_a_quaternion_of_shape_4_only(q):
    """A 2x2 q was read as (qx, qy, qz, qw), as any 4 numbers were."""
    with pytest.raises(axxb.InvalidInputError, match=r"^q: expected 4 numbers, shape \(4,\), "
                                                     r"got shape \(") as ei:
        axxb.from_quat([0, 0, 0], q)
    assert ei.value.argument == "q"
    # t and rvec keep OpenCV's 3x1 and 1x3 forms
    np.testing.assert_array_equal(axxb.from_quat([[1], [2], [3]], [0, 0, 0, 1])[:3, 3],
                                  [1, 2, 3])


def test_defaults_are_read_only_and_cannot_change_a_keyword():
    """The review's sugg_defaults_mutable: DEFAULTS["beta_deg"] = 20 made beta_deg=20 run
    with the C default 30 deg."""
    assert axxb.DEFAULTS["mode"] == "fused"
    with pytest.raises(TypeError):
        axxb.DEFAULTS["beta_deg"] = 20.0  # type: ignore[index]
    c = axxb.Calibrator(mode="paper", beta_deg=20.0)
    assert c._cfg.min_rotation_rad == math.radians(20.0)


@pytest.mark.parametrize("kw, value", [
    ("mount", ["eye-in-hand"]), ("mode", {"fused"}), ("camera_input", []),
    ("alpha_deg", 10 ** 400), ("gate_sigmas", -10 ** 400), ("max_translation", 10 ** 400),
])
def test_unhashable_and_huge_config_values_are_config_errors(kw, value):
    with pytest.raises(axxb.ConfigError) as ei:
        axxb.Calibrator(**{kw: value})
    assert ei.value.argument == kw and str(ei.value).startswith(kw)
    assert len(str(ei.value)) < 200  # a 401-digit value is cut short


#: What the messages say, for the ranges include/axxb.h documents (gate_sigmas: see below).
RANGES = {
    "alpha_deg": "degrees in [0, 90]", "beta_deg": "degrees in [0, 180]",
    "max_translation": "a finite number > 0", "orthonormal_tol": "a number in [0, 0.1]",
    "min_conditioning": "a number in [1e-07, 1)", "keyframe_deg": "degrees in (0, 180]",
    "gate_beta_deg": "degrees in [0, 180]", "search_cap": "an integer in [1, 2**32 - 1]",
}


@pytest.mark.parametrize("kw, value", [
    ("alpha_deg", 91), ("beta_deg", -1.0), ("max_translation", 0.0),
    ("orthonormal_tol", 0.5), ("min_conditioning", 1.0), ("keyframe_deg", 0.0),
    ("gate_beta_deg", 200.0), ("search_cap", 0), ("gate_sigmas", 0.5),
    ("max_translation", math.inf),  # was "expected a number > 0", which inf is
])
def test_out_of_range_messages_state_the_range(kw, value):
    with pytest.raises(axxb.ConfigError) as ei:
        axxb.Calibrator(**{kw: value})
    msg = str(ei.value)
    assert ei.value.status == "bad_config" and f"{kw}={value!r}" in msg
    if kw in RANGES:
        assert msg.endswith(f"; expected {RANGES[kw]})")
        return
    # gate_sigmas' range is C's AXXB_GATE_SIGMAS_MIN/_MAX: check that the bounds stated
    # are C's, whatever they are
    import re
    m = re.search(r"expected a number in \[(\S+), (\S+)\], or 0\)$", msg)
    assert m, msg
    lo, hi = float(m.group(1)), float(m.group(2))
    for good in (0.0, lo, hi):
        axxb.Calibrator(gate_sigmas=good)
    for bad in (math.nextafter(lo, 0), math.nextafter(hi, math.inf)):
        with pytest.raises(axxb.ConfigError):
            axxb.Calibrator(gate_sigmas=bad)


@pytest.mark.parametrize("tol", [0.5, -1.0, float("nan"), "1e-6", None, True, 10 ** 400])
def test_check_pose_validates_orthonormal_tol(tol):
    """The C check only asserts its range (compiled out): 0.5 passed a stretched matrix."""
    T = np.eye(4)
    T[0, 0] = 1.2
    with pytest.raises(axxb.ConfigError, match=r"orthonormal_tol=.*expected a number in "
                                                r"\[0, 0\.1\]") as ei:
        axxb.check_pose(T, orthonormal_tol=tol)
    assert isinstance(ei.value, ValueError) and ei.value.argument == "orthonormal_tol"
    axxb.check_pose(np.eye(4), orthonormal_tol=0.1)
    axxb.check_pose(np.eye(4), orthonormal_tol=0)
    with pytest.raises(axxb.ConfigError, match="quat_tol"):
        axxb.from_quat([0, 0, 0], [0, 0, 0, 1], quat_tol="1e-6")  # refused, not parsed
    # an int beyond the doubles keeps its sign: -10**400 was taken for +inf, and passed
    with pytest.raises(axxb.ConfigError, match="quat_tol"):
        axxb.from_quat([0, 0, 0], [0, 0, 0, 1], quat_tol=-10 ** 400)


def test_warnings_and_every_error_pickle_with_their_attributes():
    """The review's bug_pickle_warning: StreamWarning could not be unpickled."""
    import pickle

    from axxb._detect_errors import DetectWarning, ImageError, InputFileError

    objects = [
        axxb.StreamWarning("f.txt", 3, "expected 15 numbers"),
        axxb.StreamError("axxb: f:2: bad", file="f", line=2, reason="bad",
                         code=lib.AXXB_ERR_NONFINITE),
        axxb.ConfigError("alpha_deg: bad", argument="alpha_deg"),
        axxb.DegenerateError("few", code=lib.AXXB_ERR_TOO_FEW_MOTIONS),
        DetectWarning("img.png", "not_found", "no target"),
        ImageError("img.png", "not_found", "no target"),
        InputFileError("no such file", path="cam.yaml", line=4),
    ]
    for obj in objects:
        back = pickle.loads(pickle.dumps(obj))
        assert type(back) is type(obj)
        assert str(back) == str(obj) and back.args == obj.args
        assert back.__dict__ == obj.__dict__


def test_error_docstrings_say_an_unknown_keyword_is_a_type_error():
    from axxb import _errors

    assert "TypeError" in axxb.ConfigError.__doc__ and "unknown" in axxb.ConfigError.__doc__
    assert "or unknown" not in _errors.__doc__


@pytest.mark.parametrize("cls,field,words", [
    (axxb.Estimate, "covariance", "order (phi rad, dt m)"),
    (axxb.Estimate, "segment_start", "first sample since the last change"),
    (axxb.PushResult, "sample", "1-based index"),
    (axxb.BatchFit, "status", "why the online estimate was kept"),
    (axxb.Detection, None, None), (axxb.Skipped, None, None), (axxb.Camera, None, None),
    (axxb.Target, None, None), (axxb.TargetPose, None, None)])
def test_help_shows_each_field_and_its_comment(cls, field, words):
    """help() shows a class's docstring only: the fields' `#:` comments are appended to
    it as an Attributes section (axxb/_fielddoc.py)."""
    import dataclasses
    import pydoc
    text = pydoc.render_doc(cls, renderer=pydoc.plaintext)
    attributes = text[text.index("Attributes"):]
    for f in dataclasses.fields(cls):
        assert f.name in attributes
    if field is not None:
        block = attributes[attributes.index(f"{field} :"):]
        assert words in " ".join(block.split()[:40])
