"""The same stream through Python and through build/axxb (tools/axxb.c) gives bit-identical
X, the same estimates along the way, and the same bad-line reports.

Skipped when build/axxb has not been built (make tools)."""
import json
import os
import subprocess
import warnings

import numpy as np
import pytest

import axxb
from conftest import CLI, REAL_DATA, real_files
from synthetic import make_data

if not os.access(CLI, os.X_OK):
    pytest.skip(f"{CLI} is not built (make tools)", allow_module_level=True)
# The CLI is built with the Makefile's AXXB_BACKEND (make test-python passes it on).
CLI_BACKEND = os.environ.get("AXXB_BACKEND", "lapack")
if axxb.BACKEND != CLI_BACKEND:
    pytest.skip(f"the package is built with the {axxb.BACKEND} back end, build/axxb with "
                f"{CLI_BACKEND}: their results differ by rounding", allow_module_level=True)


def run_cli(*args):
    p = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, timeout=120)
    assert p.returncode in (0, 1), f"axxb {' '.join(map(str, args))}: exit {p.returncode}\n" \
                                   f"{p.stderr}"
    events = [json.loads(line) for line in p.stdout.splitlines() if line.strip()]
    assert events and events[-1]["event"] == "summary"
    return events, p.stderr.splitlines(), p.returncode


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def python_run(path, **kw):
    """Estimates made along the way, the final one, and the bad-line reports."""
    reports = []
    made = []
    reader_kw = {k: kw.pop(k) for k in ("layout", "quat_tol") if k in kw}
    mount = kw.pop("mount")
    c = axxb.Calibrator(mount=mount, **kw)
    from axxb._stream import _Reader

    last = None
    with warnings.catch_warnings(record=True) as said:  # the reader's own warnings
        warnings.simplefilter("always")

        def report(line=None):
            """The warnings so far, in their place among the reports, then line."""
            reports.extend(str(w.message) for w in said)
            said.clear()
            if line is not None:
                reports.append(line)

        # as calibrate_file reads: a matrix with NaN is the calibrator's to refuse, in the
        # CLI's order (read_stream refuses it itself, whatever the line's other matrix holds)
        r = _Reader(path, reader_kw.get("layout", "quat"), reader_kw.get("quat_tol", 1e-6),
                    lambda f, n, why: report(f"axxb: {f}:{n}: {why}"), finite_matrix=False)
        for lineno, (t, a, b) in r:
            report()
            try:
                e = c.push(a, b, t=t)
            except axxb.InvalidInputError as err:
                report(f"axxb: {r.name}:{lineno}: {err.argument}: {axxb.strerror(err.code)}")
                continue
            last = lineno
            if e is not None:
                made.append((e, lineno))
        report()
    # the end of the input: the CLI solves what fused mode deferred (axxb_refresh), and a
    # solve made then is an estimate event at the last sample
    before = c.estimate.calibrations
    final = c.refresh()
    if final.calibrations > before:
        made.append((final, last))
    return made, final, reports


def check_same(events, made, final, mount):
    # the CLI also says at once when an ok estimate stops being one (X null or a part):
    # a calibration it is not, and push returns None then
    est_events = [e for e in events if e["event"] == "estimate" and e["status"] == "ok"]
    summary = events[-1]
    assert summary["mount"] == mount
    assert len(est_events) == len(made)
    for ev, (e, lineno) in zip(est_events, made):
        assert ev["status"] == e.status == "ok"
        assert ev["sample"] == e.sample and ev["line"] == lineno
        assert ev["calibrations"] == e.calibrations
        assert ev["t"] == e.t
        assert np.array_equal(bits(np.array(ev["X"])), bits(e.X))
        assert ev["residual_rot_rad"] == e.residual_rot_rad
        assert ev["residual_trans_m"] == e.residual_trans_m
        assert ev["pair_conditioning"] == e.pair_conditioning
    assert summary["status"] == final.status
    if final.ok:
        assert np.array_equal(bits(np.array(summary["X"])), bits(final.X))
    else:
        assert summary["X"] is None


@pytest.mark.skipif(not real_files(), reason=f"real data folder {REAL_DATA} is missing")
@pytest.mark.parametrize("mode", axxb.MODES)
@pytest.mark.parametrize("path", real_files(), ids=[p.name for p in real_files()])
def test_real_streams_bit_identical(path, mode):
    events, stderr, code = run_cli("--mode", mode, path)
    mount = events[-1]["mount"]
    made, final, reports = python_run(path, mount=mount, mode=mode)
    check_same(events, made, final, mount)
    assert reports == stderr == []
    assert code == (0 if final.ok else 1)
    # and through the public one-call API
    est = axxb.calibrate_file(path, mode=mode)
    assert np.array_equal(bits(est.X), bits(final.X))


@pytest.mark.skipif(not real_files(), reason=f"real data folder {REAL_DATA} is missing")
@pytest.mark.parametrize("path", real_files(), ids=[p.name for p in real_files()])
def test_batch_refinement_bit_identical(path):
    """build/axxb --batch and calibrate_file(batch_refine=True): the same refined X and
    the same fit, on every real stream (those under 50 samples keep the online X)."""
    events, _, _ = run_cli("--batch", path)
    summary = events[-1]
    est = axxb.calibrate_file(path, batch_refine=True)
    assert summary["batch"]["status"] == est.batch.status
    assert summary["batch"]["samples_used"] == est.batch.samples_used
    assert np.array_equal(bits(np.array(summary["X"])), bits(est.X))
    if est.batch.ok:
        assert summary["batch"]["trans_m"] == est.batch.trans_m
        assert summary["sigma_trans_m"] == est.sigma_trans_m
    else:  # the online estimate stands
        assert np.array_equal(bits(est.X), bits(axxb.calibrate_file(path).X))


def test_batch_refinement_refused_where_it_does_not_apply(tmp_path):
    for args, kw in ((("--mode", "paper"), {"mode": "paper"}),
                     (("--unknown-scale",), {"unknown_scale": True}),
                     (("--camera-input", "motions"), {"camera_input": "motions"})):
        p = subprocess.run([str(CLI), "--batch", *args, os.devnull], capture_output=True,
                           text=True, timeout=60)
        assert p.returncode == 2 and "--batch refines the fused mode's estimate" in p.stderr
        with pytest.raises(axxb.ConfigError, match="batch_refine=True refines the fused"):
            axxb.calibrate_file(os.devnull, batch_refine=True, **kw)


LAYOUT_LINE = {
    "quat": lambda t, A, B: [t, *axxb.to_quat(A)[0], *axxb.to_quat(A)[1],
                             *axxb.to_quat(B)[0], *axxb.to_quat(B)[1]],
    "rvec": lambda t, A, B: [t, *axxb.to_rvec(A)[0], *axxb.to_rvec(A)[1],
                             *axxb.to_rvec(B)[0], *axxb.to_rvec(B)[1]],
    "matrix": lambda t, A, B: [t, *A[:3].ravel(), *B[:3].ravel()],
}


@pytest.mark.parametrize("layout", list(axxb.LAYOUTS))
@pytest.mark.parametrize("mount", axxb.MOUNTS)
@pytest.mark.parametrize("mode", axxb.MODES)
def test_synthetic_stream_with_bad_lines(tmp_path, rng, layout, mount, mode):
    """Noisy synthetic stream, printed with 12 digits (so quaternions are not exactly unit
    and rotations not exactly orthonormal), bad lines of every kind mixed in."""
    X, A, B = make_data(rng, 60, mount, rot_noise=1e-3, trans_noise=1e-3)
    n = axxb.LAYOUTS[layout]
    bad = ["1 2 3", "x " * n, "nan " * n, " ".join(["1e999"] * n), "1\x002",
           "0x1p0 " * (n + 11), "7 " * 40000, "# comment " * 10000, "   ", "\t# note",
           "0 " + "0 " * (n - 2) + "nan", "0 " + "inf " * (n - 1)]
    lines = [f"# mount: {mount}"]
    for i, (a, b) in enumerate(zip(A, B)):
        lines.append(" ".join("%.12g" % v for v in LAYOUT_LINE[layout](0.01 * i, a, b)))
        lines.append(bad[i % len(bad)])
    if layout == "matrix":
        skew = np.eye(4)
        skew[1, 2] = 0.01
        lines.append(" ".join("%.17g" % v for v in LAYOUT_LINE["matrix"](9.0, np.eye(4), skew)))
    p = tmp_path / f"stream-{layout}.txt"
    p.write_bytes(("\r\n".join(lines)).encode("latin-1"))
    events, stderr, code = run_cli("--layout", layout, "--mode", mode, p)
    made, final, reports = python_run(p, layout=layout, mount=mount, mode=mode)
    assert final.ok
    check_same(events, made, final, mount)
    assert reports == stderr
    assert len(reports) >= 40
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        est = axxb.calibrate_file(p, layout=layout, mode=mode)
    assert [str(x.message) for x in w] == stderr
    assert np.array_equal(bits(est.X), bits(final.X))


@pytest.mark.parametrize("mode", axxb.MODES)
def test_every_kind_of_line_end_as_the_cli_reads_it(tmp_path, rng, mode):
    """LF, CRLF and lone CR line ends mixed, a CR inside a sample line (two bad lines),
    a blank line made by CR CR LF: the same samples, X and reports as build/axxb."""
    X, A, B = make_data(rng, 60, "eye-in-hand", rot_noise=1e-3, trans_noise=1e-3)
    ends = [b"\n", b"\r\n", b"\r", b"\r\r\n"]
    data = b""
    for i, (a, b) in enumerate(zip(A, B)):
        line = " ".join("%.12g" % v for v in LAYOUT_LINE["quat"](0.01 * i, a, b)).encode()
        data += line + ends[i % len(ends)]
        if i % 9 == 4:
            data += b"1 2 3\r4 5 6\n"
    p = tmp_path / "line-ends.txt"
    p.write_bytes(data[:-1])  # and no final line end
    events, stderr, code = run_cli("--mode", mode, p)
    made, final, reports = python_run(p, mount="eye-in-hand", mode=mode)
    assert final.ok and events[-1]["samples_used"] == 60
    check_same(events, made, final, "eye-in-hand")
    assert reports == stderr
    assert len(reports) == 2 * len(range(4, 60, 9))
    with open(p, "rb") as f:
        assert np.array_equal(bits(axxb.calibrate_file(f, mode=mode, on_bad_line="skip").X),
                              bits(final.X))


def test_config_flags_match_keywords(tmp_path, rng):
    """Non-default thresholds, given in degrees on both sides, give the same bits."""
    X, A, B = make_data(rng, 80, max_angle=1.0, rot_noise=1e-3, trans_noise=1e-3)
    lines = [" ".join("%.17g" % v for v in LAYOUT_LINE["quat"](i, a, b))
             for i, (a, b) in enumerate(zip(A, B))]
    p = tmp_path / "s.txt"
    p.write_text("\n".join(lines) + "\n")
    kw = dict(mode="paper", alpha_deg=12.5, beta_deg=17.25, max_translation=0.4,
              search_cap=7, orthonormal_tol=1e-5, min_conditioning=1e-4)
    events, stderr, code = run_cli("--mode", "paper", "--mount", "eye-in-hand",
                                   "--alpha-deg", "12.5",
                                   "--beta-deg", "17.25", "--max-translation", "0.4",
                                   "--search-cap", "7", "--orthonormal-tol", "1e-5",
                                   "--min-conditioning", "1e-4", p)
    made, final, reports = python_run(p, mount="eye-in-hand", **kw)
    assert final.ok and len(made) > 1
    assert stderr == reports == []  # every flag read by the mode: no warning
    check_same(events, made, final, "eye-in-hand")


def test_unknown_sigmas_are_null_in_the_cli_and_none_in_python(tmp_path, rng):
    """An X fitted exactly by three samples (the gate off): no noise to measure."""
    X, A, B = make_data(rng, 3)
    p = tmp_path / "three.txt"
    p.write_text("".join(" ".join("%.17g" % v for v in LAYOUT_LINE["quat"](i, a, b)) + "\n"
                         for i, (a, b) in enumerate(zip(A, B))))
    events, _, _ = run_cli("--mount", "eye-in-hand", "--gate-sigmas", "0", p)
    summary = events[-1]
    est = axxb.calibrate_file(p, mount="eye-in-hand", gate_sigmas=0)
    assert summary["status"] == est.status == "ok"
    assert summary["sigma_rot_rad"] is est.sigma_rot_deg is None
    assert summary["sigma_trans_m"] is est.sigma_trans_m is None
    assert est.covariance is None
    assert np.array_equal(bits(np.array(summary["X"])), bits(est.X))


def python_file_run(path, **kw):
    """calibrate_file's estimate and every warning it gave, as CLI stderr lines."""
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        est = axxb.calibrate_file(path, **kw)
    return est, [str(x.message) for x in w]


MOVEIT = REAL_DATA / "moveit-eye-to-hand.txt"


@pytest.mark.skipif(not MOVEIT.is_file(), reason=f"{MOVEIT} is missing")
@pytest.mark.parametrize("mount", ["auto", *axxb.MOUNTS])
@pytest.mark.parametrize("head", [
    ["0 nan 0 0 0 0 0 1 0 0 0 0 0 0 1"],  # the review's: a refused first line
    ["0 0 0 0 0 0 0 2 0 0 0 0 0 0 1", "# mount: eye-in-hand"],  # then a header
    ["# mount: eye_to_hand", "#mount:Eye-To-Hand", "# mount: eye-in-handX", "# mount:"],
    ["# mount: eye-in-hand", "nan 0 0 0 0 0 0 1 0 0 0 0 0 0 1"],  # then the file's header
    ["# mount: eye-to-hand", "#\tmount:\teye-to-hand\tagain"],
    ["# Mount: eye-in-hand", "# MOUNT: eye_to_hand"],  # the key in any case
    ["# mount: eye-in-hand", "#,mount:,eye-to-hand,camera on a stand"],  # commas separate
    ["#,mount:,eye_to_hand,", ",#mount:eye-to-hand"],
], ids=["nan-line", "bad-line-then-header", "unknown-values", "two-headers", "same-twice",
        "key-case", "commas", "commas-unknown"])
def test_mount_headers_as_the_cli_reads_them(tmp_path, head, mount):
    """Headers and lines the CLI skips before the first sample: the same mount, the same
    X bit for bit and the same reports and warnings, in the same order."""
    p = tmp_path / "s.txt"
    p.write_bytes("\n".join(head).encode() + b"\n" + MOVEIT.read_bytes()
                  + b"# mount: eye-in-hand\n# mount: eye-to-hand\n# mount: Eye\n")
    events, stderr, code = run_cli("--mode", "paper", "--mount", mount, p)
    est, reports = python_file_run(p, mode="paper", mount=mount)
    assert est.mount == events[-1]["mount"]
    assert reports == stderr
    assert est.ok and np.array_equal(bits(np.array(events[-1]["X"])), bits(est.X))


def stream_lines(rng, n=20, mount="eye-to-hand"):
    X, A, B = make_data(rng, n, mount, rot_noise=1e-3, trans_noise=1e-3)
    return [f"# mount: {mount}"] + [
        " ".join(f"{v:.17g}" for v in [i, *axxb.to_quat(a)[0], *axxb.to_quat(a)[1],
                                       *axxb.to_quat(b)[0], *axxb.to_quat(b)[1]])
        for i, (a, b) in enumerate(zip(A, B))]


PAD = " " * 70000  # past the CLI's 65536-byte line limit


@pytest.mark.parametrize("name", [
    "cut\nhere.txt", "\x1b[31mred.txt", "back\\slash.txt", "données.txt",
    "rtl-\u202etxt.exe", "c1-\x9b.txt", os.fsdecode(b"bad-\xff-byte.txt"),
])
def test_file_names_in_reports_as_the_cli(tmp_path, rng, name):
    """A bad line and a header warning of a file with an odd name: the same reports,
    the name escaped alike (a newline in one forged a line of its own)."""
    p = tmp_path / name
    lines = stream_lines(rng)
    lines.insert(1, "# mount: nowhere")
    lines[7] = "nan" + lines[7][1:]
    p.write_text("\n".join(lines) + "\n")
    events, stderr, code = run_cli(p)
    est, reports = python_file_run(p)
    assert len(stderr) == 2 and reports == stderr
    assert "\n" not in "".join(stderr) and "\x1b" not in "".join(stderr)
    with pytest.raises(axxb.StreamError) as e, pytest.warns(axxb.StreamWarning):
        axxb.calibrate_file(p, on_bad_line="raise")  # the header's warning, then the line
    assert e.value.file == str(p) and str(e.value) == stderr[1]


@pytest.mark.parametrize("case", [
    "cut-mid-number", "ends-in-comment", "long-blank", "padded-sample", "long-header",
    "header-word-cut", "comment-past-limit", "field-past-limit", "long-last-line",
])
def test_line_ends_and_long_lines_as_the_cli(tmp_path, rng, case):
    """A last line without its end, and lines past the 65536-byte limit whose cut part
    is blanks, a comment or a field: the same samples, X bit for bit and reports."""
    lines = stream_lines(rng)
    end = "\n"
    if case == "cut-mid-number":
        lines[-1] = lines[-1][:-9]
        end = ""
    elif case == "ends-in-comment":
        lines.append("# the end")
        end = ""
    elif case == "long-blank":
        lines.insert(8, PAD)
    elif case == "padded-sample":
        lines[8] += PAD + "# a note"
    elif case == "long-header":  # the later header counts: read, or the X is wrong
        lines[0] = "# mount: eye-in-hand\n# mount: eye-to-hand" + PAD
    elif case == "header-word-cut":
        lines.insert(1, "# mount: " + "x" * 70000)
    elif case == "comment-past-limit":
        lines.insert(1, PAD + "# mount: eye-in-hand")
    elif case == "field-past-limit":
        lines[8] += PAD + "5"
    else:
        lines[-1] += PAD + "5"
        end = ""
    p = tmp_path / "s.txt"
    p.write_text("\n".join(lines) + end)
    events, stderr, code = run_cli(p)
    est, reports = python_file_run(p)
    assert reports == stderr
    assert est.mount == events[-1]["mount"] and est.ok
    assert np.array_equal(bits(np.array(events[-1]["X"])), bits(est.X))
    with open(p, "rb") as f:  # a file object is a whole input too
        assert python_file_run(f)[1] == stderr
    # these are said (long-header: that the later header counts); blanks and comments
    # cut, and a comment last, are not
    said = ("cut-mid-number", "long-last-line", "field-past-limit", "header-word-cut",
            "comment-past-limit", "long-header")
    assert bool(stderr) == (case in said)
    # an iterable's items are lines: none lacks an end
    as_items = python_file_run([ln + "\n" for ln in "\n".join(lines).split("\n")])[1]
    assert not [r for r in as_items if "no line end" in r]


def test_a_refused_matrix_before_the_header_as_the_cli(tmp_path, rng):
    X, A, B = make_data(rng, 20, "eye-to-hand")
    skew = np.eye(4)
    skew[0, 1] = 0.01
    rows = [LAYOUT_LINE["matrix"](0.0, np.eye(4), skew), None]
    rows += [LAYOUT_LINE["matrix"](0.01 * i, a, b) for i, (a, b) in enumerate(zip(A, B))]
    lines = ["# mount: eye-to-hand" if r is None else " ".join("%.17g" % v for v in r)
             for r in rows]
    p = tmp_path / "m.txt"
    p.write_text("\n".join(lines) + "\n")
    for extra in ([], ["--orthonormal-tol", "0.1"]):
        events, stderr, code = run_cli("--layout", "matrix", "--mode", "paper", *extra, p)
        kw = {"orthonormal_tol": 0.1} if extra else {}
        est, reports = python_file_run(p, layout="matrix", mode="paper", **kw)
        assert est.mount == events[-1]["mount"] == ("eye-in-hand" if extra else "eye-to-hand")
        assert reports == stderr and len(reports) == 1
        assert np.array_equal(bits(np.array(events[-1]["X"])), bits(est.X))
