"""read_stream and calibrate_file: the text format of DESIGN.md section 5."""
import io
import warnings

import numpy as np
import pytest

import axxb
from conftest import REAL_DATA
from synthetic import make_data


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def g(x):
    return "%.17g" % x


def quat_line(t, A, B):
    ta, qa = axxb.to_quat(A)
    tb, qb = axxb.to_quat(B)
    return " ".join(g(v) for v in [t, *ta, *qa, *tb, *qb])


def rvec_line(t, A, B):
    ta, ra = axxb.to_rvec(A)
    tb, rb = axxb.to_rvec(B)
    return " ".join(g(v) for v in [t, *ta, *ra, *tb, *rb])


def matrix_line(t, A, B):
    return " ".join(g(v) for v in [t, *A[:3].ravel(), *B[:3].ravel()])


LINE = {"quat": quat_line, "rvec": rvec_line, "matrix": matrix_line}


def write(path, lines, newline="\n", final_newline=True):
    text = newline.join(lines) + (newline if final_newline else "")
    path.write_bytes(text.encode("utf-8", errors="surrogateescape"))
    return path


@pytest.mark.parametrize("layout", list(axxb.LAYOUTS))
def test_layouts_round_trip(tmp_path, rng, layout):
    X, A, B = make_data(rng, 12, rot_noise=1e-3, trans_noise=1e-3)
    lines = [LINE[layout](0.1 * i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    p = write(tmp_path / f"s.{layout}.txt", ["# a header", ""] + lines)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        samples = list(axxb.read_stream(p, layout=layout))
    assert len(samples) == 12
    for i, s in enumerate(samples):
        t, a, b = s  # unpacks as a 3-tuple
        assert t == float(g(0.1 * i))
        assert a.shape == (4, 4) and b.shape == (4, 4)
        np.testing.assert_allclose(a, A[i], atol=1e-14)
        np.testing.assert_allclose(b, B[i], atol=1e-14)
        if layout == "matrix":
            assert np.array_equal(bits(a), bits(A[i]))
        if layout == "quat":  # the C function's conversion, exactly
            v = [float(x) for x in lines[i].split()]
            assert np.array_equal(bits(a), bits(axxb.from_quat(v[1:4], v[4:8])))
    assert s.T_base_gripper is a and s.T_camera_target is b


def test_separators_comments_crlf_and_no_final_newline(tmp_path, rng):
    X, A, B = make_data(rng, 6)
    lines = [quat_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    plain = list(axxb.read_stream(write(tmp_path / "plain.txt", lines)))
    mixed = [
        "# comment line",
        "   ",
        lines[0].replace(" ", "\t"),
        lines[1].replace(" ", ","),
        lines[2].replace(" ", ", "),
        "\t" + lines[3] + "   # trailing comment",
        "",
        lines[4].replace(" ", " \t, "),
        lines[5],
    ]
    p = write(tmp_path / "mixed.txt", mixed, newline="\r\n", final_newline=False)
    with pytest.warns(axxb.StreamWarning) as record:  # a cut file ends so too: said
        got = list(axxb.read_stream(p))
    assert [str(w.message) for w in record] == [
        f"axxb: {p}:9: warning: the last line has no line end: the input may have been cut "
        "short (the line is read as it is)"]
    assert len(got) == 6
    for s1, s2 in zip(plain, got):
        assert s1.t == s2.t
        assert np.array_equal(bits(s1.T_base_gripper), bits(s2.T_base_gripper))
        assert np.array_equal(bits(s1.T_camera_target), bits(s2.T_camera_target))


GOOD = "0 0 0 0 0 0 0 1 1 2 3 0 0 0 1"
BAD_LINES = [
    ("0 0 0 0 0 0 0 1 1 2 3 0 0 0", "expected 15 numbers (--layout quat), found 14"),
    (GOOD + " 7", "expected 15 numbers (--layout quat), found 16"),
    ("0 0 0 0 0 0 0 1 1 2 abc 0 0 0 1", 'field 11 is not a number: "abc"'),
    ("0 0 0 0 0 0 0 1 1 2 1_000 0 0 0 1", 'field 11 is not a number: "1_000"'),
    ("0 0 0 0 0 0 0 1 1 2 0x1p3q 0 0 0 1", 'field 11 is not a number: "0x1p3q"'),
    ("0 0 0 0 0 0 0 1 1 2 1e 0 0 0 1", 'field 11 is not a number: "1e"'),
    ("0 0 0 0 0 0 0 1 1 2 3\x0b 0 0 0 1", 'field 11 is not a number: "3\\x0b"'),
    ("0 0 0 0 0 0 0 1 1 2 " + "9" * 30 + "x 0 0 0 1",
     'field 11 is not a number: "' + "9" * 24 + '..."'),
    ("0 0 nan 0 0 0 0 1 1 2 3 0 0 0 1", "T_base_gripper: input contains NaN or infinity"),
    ("0 0 0 0 0 0 0 1 1 2 3 0 0 -inf 1", "T_camera_target: input contains NaN or infinity"),
    ("nan 0 0 0 0 0 0 1 1 2 3 0 0 0 1", "time t is not finite"),
    ("0 0 0 0 0 0 0 1.001 1 2 3 0 0 0 1",
     "T_base_gripper: quaternion is not of unit norm within tolerance "
     "(norm 1.001, off by 0.001; --quat-tol is 1e-06)"),
    ("0 0 0 0 0 0 0 0 1 2 3 0 0 0 1",
     "T_base_gripper: quaternion is zero (norm 0): no rotation, whatever --quat-tol"),
    ("0 0 0 0 0 0 0 1 1 2 3 0.6 0 0 0.800002",
     "T_camera_target: quaternion is not of unit norm within tolerance "
     "(norm 1.0000016, off by 1.6e-06; --quat-tol is 1e-06)"),
    ("0 0 0 0 0 0 0 1 1 2 3 0 0 0 1e999", 'field 15 is out of the range of a double: "1e999"'),
    ("0 0 0 0 0 0 0 1 1 2 3 0 0 0 -0x1p99999",
     'field 15 is out of the range of a double: "-0x1p99999"'),
    ("\x01\xff\xfe garbage \x7f", 'field 1 is not a number: "\\x01\\xff\\xfe"'),
    ("1 2 \x00 3", "NUL byte at byte 5 (binary data?)"),
    ("1 " * 30, "expected 15 numbers (--layout quat), found more than 25"),
    ("1 " * 40000, "line longer than 65536 bytes"),
    ("1 " * 40000 + "# a comment", "line longer than 65536 bytes"),
]


def test_a_sample_with_a_long_trailing_comment_is_read(tmp_path):
    """A '#' within the first 65536 bytes: the rest is comment, however long, and the
    sample before it is read, as the CLI reads it."""
    p = tmp_path / "long.txt"
    p.write_bytes((GOOD + " # " + "c" * 200000 + "\n" + GOOD + "\n").encode())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(list(axxb.read_stream(p))) == 2


def test_bad_lines_warn_and_are_skipped(tmp_path):
    lines = ["# header", GOOD]
    for bad, _ in BAD_LINES:
        lines += [bad, GOOD]
    p = tmp_path / "bad.txt"
    p.write_bytes(("\n".join(lines) + "\n").encode("latin-1"))
    with pytest.warns(axxb.StreamWarning) as record:
        samples = list(axxb.read_stream(p))
    assert len(samples) == len(BAD_LINES) + 1
    assert len(record) == len(BAD_LINES)
    for w, (bad, reason), k in zip(record, BAD_LINES, range(len(BAD_LINES))):
        m = w.message
        assert isinstance(m, axxb.StreamWarning)
        assert m.file == str(p) and m.line == 3 + 2 * k
        if reason is not None:
            assert m.reason == reason
        assert str(m) == f"axxb: {p}:{m.line}: {m.reason}"


def test_a_long_rotation_vector_is_a_bad_line(tmp_path):
    """layout="rvec": a rotation vector longer than 1e6 rad is reported, as the CLI
    reports it, and skipped; the lines around it are read."""
    good = "0 0.1 0.2 0.3 0 0 0.5 0.1 0.2 0.3 0.5 0 0"
    p = write(tmp_path / "r.txt", [good, "1 0.1 0.2 0.3 0 2e6 0 0.1 0.2 0.3 0 0 0", good])
    with pytest.warns(axxb.StreamWarning) as record:
        samples = list(axxb.read_stream(p, layout="rvec"))
    assert len(samples) == 2 and [w.message.line for w in record] == [2]
    assert record[0].message.reason == "T_base_gripper: rotation vector longer than 1e6 rad"


def test_on_bad_line_options(tmp_path):
    p = write(tmp_path / "b.txt", [GOOD, "1 2 3", GOOD, "x"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(list(axxb.read_stream(p, on_bad_line="skip"))) == 2
        seen = []
        out = list(axxb.read_stream(p, on_bad_line=lambda f, n, r: seen.append((f, n, r))))
    assert len(out) == 2
    assert seen == [(str(p), 2, "expected 15 numbers (--layout quat), found 3"),
                    (str(p), 4, 'field 1 is not a number: "x"')]
    it = axxb.read_stream(p, on_bad_line="raise")
    next(it)
    with pytest.raises(axxb.StreamError) as ei:
        next(it)
    e = ei.value
    assert isinstance(e, ValueError) and (e.file, e.line) == (str(p), 2)
    assert str(e) == f"axxb: {p}:2: expected 15 numbers (--layout quat), found 3"
    with pytest.raises(axxb.ConfigError):
        list(axxb.read_stream(p, on_bad_line="ignore"))
    with pytest.raises(axxb.ConfigError):
        list(axxb.read_stream(p, layout="euler"))


def test_quaternion_tolerance(tmp_path):
    off = "0 0 0 0 0 0 0 1.00001 1 2 3 0 0 0 1"
    p = write(tmp_path / "q.txt", [off])
    with pytest.warns(axxb.StreamWarning, match="not of unit norm"):
        assert list(axxb.read_stream(p)) == []
    (s,) = list(axxb.read_stream(p, quat_tol=1e-4))
    np.testing.assert_array_equal(s.T_base_gripper, np.eye(4))
    assert axxb.DEFAULT_QUAT_TOL == 1e-6
    with pytest.raises(axxb.ConfigError):
        list(axxb.read_stream(p, quat_tol=float("nan")))


def test_sources_path_file_binary_iterable(tmp_path, rng):
    X, A, B = make_data(rng, 5)
    lines = [quat_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    p = write(tmp_path / "s.txt", lines)
    ref = [s.T_camera_target for s in axxb.read_stream(p)]
    with open(p) as f:
        got1 = [s.T_camera_target for s in axxb.read_stream(f)]
    with open(p, "rb") as f:
        got2 = [s.T_camera_target for s in axxb.read_stream(f)]
    got3 = [s.T_camera_target for s in axxb.read_stream(io.StringIO("\n".join(lines) + "\n"))]
    got4 = [s.T_camera_target for s in axxb.read_stream(lines)]
    got5 = [s.T_camera_target for s in axxb.read_stream(str(p))]
    for got in (got1, got2, got3, got4, got5):
        assert all(np.array_equal(bits(a), bits(b)) for a, b in zip(ref, got))
    with pytest.warns(axxb.StreamWarning, match=r"^axxb: <stream>:2: "):
        list(axxb.read_stream(io.StringIO(lines[0] + "\nbad\n")))


@pytest.mark.parametrize("layout", list(axxb.LAYOUTS))
@pytest.mark.parametrize("mount", axxb.MOUNTS)
def test_calibrate_file_bad_lines_change_nothing(tmp_path, rng, layout, mount):
    """The estimate from a file with bad lines mixed in equals the estimate from the same
    file without them, bit for bit; rigidity errors (caught when pushed) are reported
    with their line number too."""
    X, A, B = make_data(rng, 30, mount, rot_noise=1e-3, trans_noise=1e-3)
    lines = [LINE[layout](i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    clean = write(tmp_path / "clean.txt", lines)
    n = axxb.LAYOUTS[layout]
    bad = ["1 2 3", "# just a comment", " ".join(["nan"] * n), "\x01\x02"]
    if layout == "matrix":  # parses, but is no rotation: rejected by the calibrator
        skew = np.eye(4)
        skew[0, 1] = 0.01
        bad.append(matrix_line(0.0, skew, np.eye(4)))
    dirty_lines = []
    for i, line in enumerate(lines):
        dirty_lines.append(line)
        dirty_lines.append(bad[i % len(bad)])
    dirty = write(tmp_path / "dirty.txt", dirty_lines)
    e1 = axxb.calibrate_file(clean, layout=layout, mount=mount)
    with pytest.warns(axxb.StreamWarning) as record:
        e2 = axxb.calibrate_file(dirty, layout=layout, mount=mount)
    assert e1.ok and e2.ok
    assert np.array_equal(bits(e1.X), bits(e2.X))
    assert (e1.sample, e1.calibrations, e1.t) == (e2.sample, e2.calibrations, e2.t)
    np.testing.assert_allclose(e1.X, X, atol=0.05)
    reasons = [w.message.reason for w in record]
    if layout == "matrix":
        assert any(r == "T_base_gripper: rotation block is not orthonormal within tolerance"
                   for r in reasons)
    # calibrate_file is read_stream + Calibrator.push, and the refresh batches end with
    c = axxb.Calibrator(mount=mount)
    for s in axxb.read_stream(clean, layout=layout):
        c.push(s.T_base_gripper, s.T_camera_target, t=s.t)
    assert np.array_equal(bits(c.refresh().X), bits(e1.X))


def test_number_forms_strtod_accepts():
    """Every form C's strtod reads in full is a number here too, with the same value."""
    plain = list(axxb.read_stream(["0.5 1 -2 0.25 0 0 0 1 1e-3 2 3 0 0 0 1"]))[0]
    forms = list(axxb.read_stream(["+.5, 0x1p0\t-0X2.0P0 0x.4 0x0p0 +0. 0e5 1. 1E-3 0x2 3.0e0 0 0 "
                                   "0 0x1"]))[0]
    assert plain.t == forms.t == 0.5
    assert np.array_equal(bits(plain.T_base_gripper), bits(forms.T_base_gripper))
    assert np.array_equal(bits(plain.T_camera_target), bits(forms.T_camera_target))
    # 1e-320 is subnormal: accepted, as strtod does (it sets ERANGE but returns it)
    (s,) = list(axxb.read_stream(["1e-320 0 0 0 0 0 0 1 1 2 3 0 0 0 1"]))
    assert s.t == 1e-320


def test_calibrate_file_mount_auto_reads_the_header(tmp_path, rng):
    X, A, B = make_data(rng, 20, "eye-to-hand")
    lines = ["# mount: eye-to-hand (the calibration solves T_base_camera)"]
    lines += [quat_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    p = write(tmp_path / "e2h.txt", lines)
    auto = axxb.calibrate_file(p)
    assert auto.mount == "eye-to-hand"
    np.testing.assert_allclose(auto.X, X, atol=1e-9)
    explicit = axxb.calibrate_file(p, mount="eye-to-hand")
    assert np.array_equal(bits(auto.X), bits(explicit.X))
    with pytest.warns(axxb.StreamWarning, match="the calibration runs eye-in-hand"):
        assert axxb.calibrate_file(p, mount="eye-in-hand").mount == "eye-in-hand"
    # no header: eye-in-hand; a header after the first sample line does not count
    q = write(tmp_path / "late.txt", lines[1:3] + lines[:1] + lines[3:])
    with pytest.warns(axxb.StreamWarning, match="the calibration runs eye-in-hand"):
        assert axxb.calibrate_file(q).mount == "eye-in-hand"
    with pytest.raises(axxb.ConfigError):
        axxb.calibrate_file(p, mount="fixed")
    with pytest.raises(axxb.ConfigError):
        axxb.calibrate_file(p, alpha_deg=-5)
    empty = axxb.calibrate_file(write(tmp_path / "empty.txt", lines[:1]))
    assert empty.status == "too_few_motions" and empty.mount == "eye-to-hand"


def test_a_byte_order_mark_before_the_first_line_is_dropped(tmp_path, rng):
    """Windows editors write a UTF-8 byte-order mark; it hid a first-line mount header
    (the line was a bad sample line, and the stream ran eye-in-hand). As the CLI's
    reader does, it is dropped before the first line only."""
    X, A, B = make_data(rng, 20, "eye-to-hand")
    lines = ["# mount: eye-to-hand"] + [quat_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    plain = write(tmp_path / "plain.txt", lines)
    marked = write(tmp_path / "bom.txt", ["\ufeff" + lines[0]] + lines[1:])
    assert marked.read_bytes().startswith(b"\xef\xbb\xbf# mount")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        e = axxb.calibrate_file(marked)
    assert e.mount == "eye-to-hand"
    assert np.array_equal(bits(e.X), bits(axxb.calibrate_file(plain).X))
    # only before the first line: elsewhere it is a bad line, as any stray bytes are
    later = write(tmp_path / "late.txt", lines[:2] + ["\ufeff" + lines[2]] + lines[3:])
    with pytest.warns(axxb.StreamWarning, match=":3:"):
        assert len(list(axxb.read_stream(later))) == len(lines) - 2


# ---- mount headers, as build/axxb reads them --------------------------------------------
MOVEIT = REAL_DATA / "moveit-eye-to-hand.txt"
needs_moveit = pytest.mark.skipif(not MOVEIT.is_file(), reason=f"{MOVEIT} is missing")


def header_warnings(record):
    return [str(w.message) for w in record
            if isinstance(w.message, axxb.StreamWarning) and w.message.reason.startswith(
                "warning: ")]


def calibrate_recording(path, **kw):
    """calibrate_file, and every warning it gave (none filtered out)."""
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        est = axxb.calibrate_file(path, **kw)
    return est, record


@needs_moveit
@pytest.mark.parametrize("bad", [
    "0 nan 0 0 0 0 0 1 0 0 0 0 0 0 1",  # the review's: a NaN in a pose
    "0 0 0 0 0 0 0 1.5 0 0 0 0 0 0 1",  # not a unit quaternion
    "nan 0 0 0 0 0 0 1 0 0 0 0 0 0 1",  # t not finite
    "0 1 2 3",  # wrong field count
])
def test_a_skipped_line_does_not_end_the_header(tmp_path, bad):
    """A line reported and skipped before the header is no sample: the "# mount:" after
    it still counts, and the X is bit for bit the one of the file without the line."""
    text = MOVEIT.read_bytes()
    p = tmp_path / "bad-first.txt"
    p.write_bytes(bad.encode() + b"\n" + text)
    clean, _ = calibrate_recording(MOVEIT, mode="paper")
    est, record = calibrate_recording(p, mode="paper")
    assert clean.mount == est.mount == "eye-to-hand"
    assert np.array_equal(bits(est.X), bits(clean.X))
    assert [w.message.line for w in record] == [1]  # the bad line, no header warning


def test_a_sample_the_calibrator_refuses_does_not_end_the_header(tmp_path, rng):
    """The matrix layout: a line that parses but is no rigid transform is refused by the
    calibrator's own check (axxb_tf_check), before the mount is fixed."""
    X, A, B = make_data(rng, 20, "eye-to-hand")
    skew = np.eye(4)
    skew[0, 1] = 0.01
    lines = [matrix_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    clean = write(tmp_path / "clean.txt", ["# mount: eye-to-hand"] + lines)
    dirty = write(tmp_path / "dirty.txt",
                  [matrix_line(0, np.eye(4), skew), "# mount: eye-to-hand"] + lines)
    e1, _ = calibrate_recording(clean, layout="matrix", mode="paper")
    e2, record = calibrate_recording(dirty, layout="matrix", mode="paper")
    assert e1.mount == e2.mount == "eye-to-hand" and e2.ok
    assert np.array_equal(bits(e1.X), bits(e2.X))
    assert [str(w.message) for w in record] == [
        f"axxb: {dirty}:1: T_camera_target: rotation block is not orthonormal within tolerance"]
    # as the calibrator checks: with its tolerance, the same line is a sample
    e3, record = calibrate_recording(dirty, layout="matrix", mode="paper", orthonormal_tol=0.1)
    assert e3.mount == "eye-in-hand"  # the header came after the first sample
    assert [str(w.message) for w in record] == [
        f"axxb: {dirty}:2: warning: the stream says eye-to-hand, the calibration runs "
        "eye-in-hand"]


@pytest.mark.parametrize("value", ["eye_to_hand", "Eye-To-Hand", "eye-in-handX", "fixed",
                                   "eye-to-hand;", ""])
@pytest.mark.parametrize("on_bad_line", ["warn", "skip", "raise"])
def test_an_unknown_mount_warns_and_is_ignored(tmp_path, rng, value, on_bad_line):
    X, A, B = make_data(rng, 12, "eye-to-hand")
    lines = [quat_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    note = " (and a note)" if value else ""  # else the note would be the value
    p = write(tmp_path / "s.txt", ["# mount: eye-to-hand", f"#mount:\t{value}{note}"] + lines)
    est, record = calibrate_recording(p, on_bad_line=on_bad_line)
    assert est.mount == "eye-to-hand"  # the known header before it still counts
    assert [str(w.message) for w in record] == [
        f"axxb: {p}:2: warning: unknown mount '{value}' in the header (expected eye-in-hand "
        "or eye-to-hand); ignored"]
    w = record[0].message
    assert (w.file, w.line) == (str(p), 2)
    alone = write(tmp_path / "alone.txt", [f"# mount: {value}"] + lines)
    est, record = calibrate_recording(alone, on_bad_line=on_bad_line)
    assert est.mount == "eye-in-hand" and len(header_warnings(record)) == 1


def test_two_headers_the_later_counts(tmp_path, rng):
    X, A, B = make_data(rng, 12, "eye-to-hand")
    lines = [quat_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    p = write(tmp_path / "s.txt", ["# a note", "# mount: eye-in-hand", "",
                                   "# mount: eye-to-hand (second thoughts)"] + lines)
    est, record = calibrate_recording(p, on_bad_line="skip")
    assert est.mount == "eye-to-hand"
    np.testing.assert_allclose(est.X, X, atol=1e-9)
    assert [str(w.message) for w in record] == [
        f"axxb: {p}:4: warning: the stream said eye-in-hand (line 2), this header says "
        "eye-to-hand; the later one counts"]
    # the same mount twice says nothing; a third header compares with the one that counts
    q = write(tmp_path / "q.txt", ["# mount: eye-to-hand", "# mount: eye-to-hand",
                                   "# mount: eye-in-hand"] + lines)
    est, record = calibrate_recording(q)
    assert est.mount == "eye-in-hand"
    assert [str(w.message) for w in record] == [
        f"axxb: {q}:3: warning: the stream said eye-to-hand (line 2), this header says "
        "eye-in-hand; the later one counts"]


@needs_moveit
def test_a_header_against_the_mount_given_warns(tmp_path):
    """mount= given: a header naming the other mount warns, as the CLI does on stderr."""
    est, record = calibrate_recording(MOVEIT, mount="eye-in-hand")
    assert est.mount == "eye-in-hand"
    assert [str(w.message) for w in record] == [
        f"axxb: {MOVEIT}:3: warning: the stream says eye-to-hand, the calibration runs "
        "eye-in-hand"]
    est, record = calibrate_recording(MOVEIT, mount="eye-to-hand")
    assert record == []


def test_a_header_after_the_first_sample_warns_when_it_differs(tmp_path, rng):
    X, A, B = make_data(rng, 12)
    lines = [quat_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    p = write(tmp_path / "s.txt", lines[:2] + ["# mount: eye-to-hand", "# mount: eye-in-hand"]
              + lines[2:])
    est, record = calibrate_recording(p, on_bad_line="raise")
    assert est.mount == "eye-in-hand"
    assert [str(w.message) for w in record] == [
        f"axxb: {p}:3: warning: the stream says eye-to-hand, the calibration runs eye-in-hand"]
    w = record[0].message
    assert isinstance(w, axxb.StreamWarning) and (w.file, w.line) == (str(p), 3)
    # read_stream does not use the mount: it says nothing about headers
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(list(axxb.read_stream(p))) == 12


def test_warnings_point_at_the_callers_line(tmp_path, rng):
    """The review's bug_warning_location: a fixed stacklevel put some of calibrate_file's
    warnings (C-refused samples, lines bad among headers) in _stream.py."""
    X, A, B = make_data(rng, 8)
    good = [matrix_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    skew = A[2].copy()
    skew[0, 1] += 1e-3  # parses; the calibrator refuses it
    p = write(tmp_path / "m.txt", ["# mount: eye_to_hand", "# mount: eye-in-hand",
                                   "bad", good[0], good[1], matrix_line(2, skew, B[2]),
                                   "1 2", *good[3:], "# mount: eye-to-hand"])
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        axxb.calibrate_file(p, layout="matrix")
        list(axxb.read_stream(p, layout="matrix"))
        it = axxb.read_stream(p, layout="matrix")
        for _ in it:
            pass
    reasons = [w.message.reason for w in record]
    assert any("unknown mount" in r for r in reasons)  # headers
    assert any("not orthonormal" in r for r in reasons)  # refused by the calibrator
    assert any("not a number" in r for r in reasons)  # parse errors
    for w in record:
        assert isinstance(w.message, axxb.StreamWarning)
        assert w.filename == __file__, (w.filename, str(w.message))


def test_read_stream_checks_its_arguments_at_the_call(tmp_path):
    p = write(tmp_path / "s.txt", [GOOD])
    with pytest.raises(axxb.ConfigError, match="layout='x'"):
        axxb.read_stream(p, layout="x")
    with pytest.raises(axxb.ConfigError, match="on_bad_line"):
        axxb.read_stream(p, on_bad_line="ignore")
    with pytest.raises(axxb.ConfigError, match="quat_tol"):
        axxb.read_stream(p, quat_tol=-1)
    assert len(list(axxb.read_stream(p))) == 1


def test_a_lone_cr_ends_a_line_in_every_kind_of_source(tmp_path):
    """A path, a binary file, a text-mode file and an iterable of lines split alike: at
    LF, CRLF and a lone CR (tools/stream.c's rule, and Python's universal newlines)."""
    p = tmp_path / "cr.txt"
    p.write_bytes((GOOD + "\r" + GOOD + "\r\n" + GOOD + "\r").encode())
    assert len(list(axxb.read_stream(p))) == 3
    with open(p, "rb") as f:
        assert len(list(axxb.read_stream(f))) == 3
    with open(p) as f:
        assert len(list(axxb.read_stream(f))) == 3
    # an item ending in CR, then one starting with its LF: one line end, not two
    items = [(GOOD + "\r").encode(), b"\n", (GOOD + "\r").encode(), ("\n" + GOOD).encode()]
    assert len(list(axxb.read_stream(items))) == 3
    reports = []
    assert len(list(axxb.read_stream([b"1 2\r" + GOOD.encode()],
                                     on_bad_line=lambda *a: reports.append(a)))) == 1
    assert [r[1:] for r in reports] == [(1, "expected 15 numbers (--layout quat), found 2")]
    doc = axxb._stream.__doc__
    assert "lone CR" in doc


def test_an_item_of_many_lf_lines_is_many_lines():
    """What f.read() returns, as one item: its LFs end lines as in a file (the fast path
    for one line an item took it whole, and lost every sample of it to one bad line)."""
    text = GOOD + "\n" + "1 2\n" + GOOD + "\n" + GOOD
    reports = []
    for item in (text, text.encode(), text + "\n"):
        reports.clear()
        assert len(list(axxb.read_stream([item], on_bad_line=lambda *a: reports.append(a)))) == 3
        assert [r[1:] for r in reports] == [(2, "expected 15 numbers (--layout quat), found 2")]


def test_a_matrix_a_little_off_is_reported_as_the_cli_reports_it(tmp_path, rng):
    """build/axxb says how far off a matrix refused as not orthonormal by up to 1e-3 is
    (tools/axxb.c); calibrate_file's report is the same text."""
    import subprocess

    from conftest import CLI

    X, A, B = make_data(rng, 10)
    rounded = A[4].copy()
    rounded[:3, :3] = np.round(rounded[:3, :3], 5)
    far = A[6].copy()
    far[0, 1] += 1e-2
    lines = [matrix_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    lines[4] = matrix_line(4, rounded, B[4])
    lines[6] = matrix_line(6, far, B[6])
    p = write(tmp_path / "m.txt", lines)
    seen = []
    axxb.calibrate_file(p, layout="matrix", on_bad_line=lambda f, n, r: seen.append((n, r)))
    assert [n for n, _ in seen] == [5, 7]
    assert seen[0][1].startswith("T_base_gripper: rotation block is not orthonormal within "
                                 "tolerance (off by ") and "--orthonormal-tol" in seen[0][1]
    assert seen[1][1] == "T_base_gripper: rotation block is not orthonormal within tolerance"
    if CLI.exists():
        run = subprocess.run([str(CLI), "--layout", "matrix", str(p)], capture_output=True,
                             text=True)
        assert run.stderr.splitlines()[:2] == [f"axxb: {p}:{n}: {r}" for n, r in seen]


def test_a_millimetre_stream_with_d_in_metres_gives_a_unit_warning(tmp_path):
    """Poses in millimetres with max_translation in metres: no motion is used, and the
    batch functions say why, as the CLI does on stderr; with d in millimetres, no
    warning and an estimate."""
    rng = np.random.default_rng(7)
    X, A, B = make_data(rng, 40)
    A, B = A.copy(), B.copy()
    A[:, :3, 3] *= 1000.0
    B[:, :3, 3] *= 1000.0
    with pytest.warns(axxb.UnitWarning, match=r"pass max_translation=2000") as w:
        est = axxb.calibrate(A, B)
    assert not est.ok and w[0].filename == __file__
    p = tmp_path / "mm.txt"
    p.write_text("".join(f"{i} " + " ".join(f"{v:.17g}" for v in
                                           (*axxb.to_quat(a)[0], *axxb.to_quat(a)[1],
                                            *axxb.to_quat(b)[0], *axxb.to_quat(b)[1])) + "\n"
                         for i, (a, b) in enumerate(zip(A, B))))
    with pytest.warns(axxb.UnitWarning, match=r"pass max_translation=2000"):
        assert not axxb.calibrate_file(p).ok
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert axxb.calibrate(A, B, max_translation=2000.0).ok
        assert axxb.calibrate_file(p, max_translation=2000.0).ok


def test_a_file_in_another_layout_ends_with_the_layout_to_pass(tmp_path, rng):
    """No line read, lines of another layout's count: a ConfigWarning names it, as the
    CLI's hint does on stderr; none when any sample was read."""
    X, A, B = make_data(rng, 12)
    p = write(tmp_path / "r.txt", [rvec_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))])
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        est = axxb.calibrate_file(p, on_bad_line="skip")
    assert est.status == "too_few_motions"
    assert [str(x.message) for x in w if isinstance(x.message, axxb.ConfigWarning)] == [
        "no line had the 15 numbers of layout='quat', 12 had the 13 of layout='rvec': "
        "pass layout='rvec'"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", axxb.ConfigWarning)
        assert axxb.calibrate_file(p, layout="rvec").ok
        q = write(tmp_path / "q.txt", [rvec_line(0, A[0], B[0])] +
                  [quat_line(i, a, b) for i, (a, b) in enumerate(zip(A, B))])
        with pytest.warns(axxb.StreamWarning):
            assert axxb.calibrate_file(q).ok  # one line refused, the rest read
        one_each = write(tmp_path / "e.txt", ["0 0 0 0 0 0 0 2 0 0 0 0 0 0 1",
                                              "1 0 0 0 0 0 0 0 0 0 0 0 0"])
        assert not axxb.calibrate_file(one_each, on_bad_line="skip").ok  # a quat line, refused
    with warnings.catch_warnings(record=True) as w:  # said once, not by the probe too
        warnings.simplefilter("always")
        axxb.calibrate_file(p, layout="rvec", mode="paper", gate_sigmas=5)
    assert [str(x.message) for x in w] == ["gate_sigmas=5 has no effect in mode='paper'"]


def test_a_matrix_line_with_nan_or_inf_is_a_bad_line_of_read_stream(tmp_path):
    """As in the other layouts (the matrix layout yielded NaN poses as read), and with
    the report calibrate_file and the CLI give it, which find it when pushing."""
    g = "1 0 0 0.1 0 1 0 0.2 0 0 1 0.3"
    p = tmp_path / "nan.txt"
    p.write_text(f"0 {g} {g}\n1 nan{g[1:]} {g}\n2 {g} {g[:-3]}inf\n")
    for read in (lambda f: list(axxb.read_stream(p, layout="matrix", on_bad_line=f)),
                 lambda f: axxb.calibrate_file(p, layout="matrix", on_bad_line=f)):
        reports = []
        out = read(lambda *a: reports.append(a[1:]))
        assert reports == [(2, "T_base_gripper: input contains NaN or infinity"),
                           (3, "T_camera_target: input contains NaN or infinity")]
    assert len(out := list(axxb.read_stream(p, layout="matrix", on_bad_line="skip"))) == 1
    assert np.isfinite(out[0][1]).all() and np.isfinite(out[0][2]).all()
