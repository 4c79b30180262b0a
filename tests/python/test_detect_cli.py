"""axxb-detect, the command: a synthetic eye-in-hand folder (images rendered from known
poses, a robot log consistent with a known X) through tools/axxb-detect, each bad input
reported by name and skipped with the other lines unchanged, and the stream through
build/axxb."""
import json
import math
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

import axxb  # noqa: E402
from axxb import detect  # noqa: E402
from conftest import CLI, REPO  # noqa: E402

import detect_render as dr  # noqa: E402
from synthetic import inv, tf  # noqa: E402

LAUNCHER = REPO / "tools" / "axxb-detect"
N_IMAGES = 8
TARGET = {"type": "chessboard", "inner_corners": [9, 6], "square_m": 0.025}
OUTLINE = dr.outline_of(-0.025, -0.025, 0.25, 0.175)


# The truth of the synthetic folder: X = T_gripper_camera, the board fixed in the base.
X_TRUE = tf(dr.rot([0.3, -0.2, 1.0], 1.2), [0.04, -0.06, 0.09])
T_BASE_TARGET = tf(dr.rot([0, 0, 1], 0.4), [0.6, 0.1, -0.05])


def in_view_pose(rng):
    """A board pose turned by a wide angle about the optical axis too (so that motions
    between views rotate enough for the paper's rules), the board wholly in view."""
    while True:
        T_ct = dr.board_pose(rng, OUTLINE, min_tilt_deg=15, max_tilt_deg=40)
        T_ct = tf(dr.rot([0, 0, 1], rng.uniform(-math.pi, math.pi)), [0, 0, 0]) @ T_ct
        p = dr._project(T_ct, OUTLINE)
        if p is not None and p.min() > 15 and (p[:, 0] < dr.W - 16).all() and \
                (p[:, 1] < dr.H - 16).all():
            return T_ct


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """camera.json, target.json, robot.txt and image-1..8.png; returns (path, poses)."""
    d = tmp_path_factory.mktemp("detect-folder")
    rng = np.random.default_rng(20240609)
    tex = dr.chessboard_texture(9, 6, 0.025)
    (d / "camera.json").write_text(json.dumps({
        "model": "pinhole", "width": dr.W, "height": dr.H, "fx": dr.FX, "fy": dr.FY,
        "cx": dr.CX, "cy": dr.CY, "dist": [0, 0, 0, 0, 0]}))
    (d / "target.json").write_text(json.dumps(TARGET))
    lines = ["# image  T_base_gripper (x y z qx qy qz qw)"]
    truth = {}
    for i in range(1, N_IMAGES + 1):
        T_ct = in_view_pose(rng)
        # eye-in-hand: T_base_gripper X T_camera_target = T_base_target
        T_bg = T_BASE_TARGET @ inv(T_ct) @ inv(X_TRUE)
        t, q = axxb.to_quat(T_bg)
        name = f"image-{i}.png"
        lines.append(name + "  " + " ".join(repr(float(v)) for v in list(t) + list(q)))
        cv2.imwrite(str(d / name), dr.render(tex, T_ct, rng=rng))
        truth[name] = T_ct
    (d / "robot.txt").write_text("\n".join(lines) + "\n")
    return d, truth


def run(folder_path, *args, robot=None, camera=None, target=None, check_rc=None):
    """tools/axxb-detect in folder_path, with this interpreter; (rc, stdout, stderr)."""
    argv = [str(LAUNCHER), "--camera", camera or "camera.json", "--target",
            target or "target.json", "--robot", robot or "robot.txt", *map(str, args)]
    env = dict(os.environ, AXXB_PYTHON=sys.executable)
    p = subprocess.run(argv, cwd=folder_path, capture_output=True, text=True, env=env,
                       timeout=120)
    if check_rc is not None:
        assert p.returncode == check_rc, p.stderr
    return p.returncode, p.stdout, p.stderr


@pytest.fixture(scope="module")
def baseline(folder):
    d, _ = folder
    rc, out, err = run(d, check_rc=0)
    assert err == ""
    return out


def without(stream, image):
    return "".join(line for line in stream.splitlines(keepends=True)
                   if f"# image={image} " not in line)


def sample_lines(stream):
    return [line for line in stream.splitlines() if line and not line.startswith("#")]


def test_every_image_gives_its_true_pose(folder, baseline):
    _, truth = folder
    lines = sample_lines(baseline)
    assert len(lines) == N_IMAGES
    for i, line in enumerate(lines, 1):
        nums, comment = line.split("#", 1)
        v = [float(x) for x in nums.split()]
        assert len(v) == 15 and v[0] == i
        assert f"image=image-{i}.png " in comment and "points=54" in comment
        T = axxb.from_quat(v[8:11], v[11:15])
        r, t = dr.pose_error(truth[f"image-{i}.png"], T)
        assert r < 0.1 and t < 1.0, (i, r, t)
        rms = float(comment.split("rms_px=")[1].split()[0])
        assert 0 < rms < 0.2


@pytest.mark.parametrize("mode", ["paper", "default"])
def test_the_stream_is_what_build_axxb_reads(folder, baseline, mode):
    """No bad-line report (the trailing comments are comments), an estimate near the
    truth, and the Python API's estimate is build/axxb's, bit for bit (when both are
    built from the same sources, as make test-python does)."""
    if not os.access(CLI, os.X_OK):
        pytest.skip("build/axxb is not built (make)")
    d, _ = folder
    args = [str(CLI)] + (["--mode", mode] if mode != "default" else [])
    p = subprocess.run(args, input=baseline, capture_output=True, text=True, timeout=60)
    assert p.stderr == "", p.stderr
    summary = json.loads(p.stdout.splitlines()[-1])
    assert summary["event"] == "summary" and summary["status"] == "ok", summary
    X = np.array(summary["X"])
    r, t = dr.pose_error(X_TRUE, X)
    print(f"{summary['mode']}: X within {r:.4f} deg, {t:.4f} mm of the truth")
    assert r < 0.1 and t < 1.0
    dets = detect.detect_poses(d / "robot.txt", d / "camera.json", d / "target.json",
                               on_skip="raise")
    est = dets.calibrate(mount="eye-in-hand", mode=summary["mode"])
    assert est.X.tolist() == summary["X"]


def test_api_writes_the_commands_stream(folder, baseline, tmp_path):
    d, _ = folder
    dets = detect.detect_poses(str(d / "robot.txt"), str(d / "camera.json"),
                               str(d / "target.json"))
    out = tmp_path / "s.txt"
    dets.write(out)
    # the header names the camera file as given: compare the sample lines
    assert sample_lines(out.read_text()) == sample_lines(baseline)
    assert dets.skipped == [] and len(dets) == N_IMAGES
    assert dets.T_camera_target.shape == (N_IMAGES, 4, 4)


def test_images_given_as_a_folder_or_files(folder, baseline):
    d, _ = folder
    assert run(d, ".", check_rc=0)[1] == baseline
    files = sorted(p.name for p in d.glob("*.png"))[::-1]  # order of ROBOT, not of args
    assert run(d, *files, check_rc=0)[1] == baseline


def test_an_image_given_twice_is_read_once(folder, baseline, tmp_path):
    """A folder and one of its files, a file twice, a symbolic link to a file given:
    one image, used, and not reported as named by no robot line (it was, once)."""
    d, _ = folder
    rc, out, err = run(d, ".", "image-3.png", "./image-3.png", d / "image-5.png",
                       check_rc=0)
    assert out == baseline and err == ""
    link = tmp_path / "image-4.png"
    link.symlink_to(d / "image-4.png")
    files = sorted(p.name for p in d.glob("*.png"))
    rc, out, err = run(d, *files, link, check_rc=0)
    assert out == baseline and err == ""
    # a link under a name no robot line uses, sorted before the name one does: the named
    # one is read (it was skipped, and its robot line with it, while the link was kept)
    (tmp_path / "with-link").mkdir()
    work = copy_folder(d, tmp_path / "with-link")
    (work / "a-copy.png").symlink_to(work / "image-3.png")
    rc, out, err = run(work, ".", check_rc=0)
    assert sample_lines(out) == sample_lines(baseline) and err == ""


def test_api_takes_one_path_as_one_file_or_folder(folder, baseline):
    """images="folder" was read letter by letter, images=Path(...) was a TypeError."""
    d, _ = folder
    args = (d / "robot.txt", d / "camera.json", d / "target.json")
    for images in (str(d), d, [d, d / "image-2.png"]):
        dets = detect.detect_poses(*args, images=images, on_skip="raise")
        assert sample_lines("\n".join(dets.lines())) == sample_lines(baseline)
    dets = detect.detect_poses(*args, images=d / "image-2.png", on_skip="skip")
    assert [x.name for x in dets] == ["image-2.png"]
    assert {s.kind for s in dets.skipped} == {"no_image"} and len(dets.skipped) == 7


def test_unreadable_image(folder, baseline, tmp_path):
    d, _ = folder
    work = copy_folder(d, tmp_path)
    (work / "image-3.png").write_bytes(b"BM but not really")  # (a PNG's: test_a_truncated_..)
    rc, out, err = run(work, check_rc=0)
    assert out == without(baseline, "image-3.png")
    assert "image-3.png: cannot read the image" in err and "skipped" in err


def with_exif_orientation(jpeg, orientation):
    """A JPEG's bytes with an EXIF APP1 segment holding only the Orientation tag."""
    import struct

    tiff = (b"II*\x00" + struct.pack("<IH", 8, 1)
            + struct.pack("<HHIHH", 0x0112, 3, 1, orientation, 0) + struct.pack("<I", 0))
    app1 = b"\xff\xe1" + struct.pack(">H", 8 + len(tiff)) + b"Exif\x00\x00" + tiff
    assert jpeg[:2] == b"\xff\xd8"
    return jpeg[:2] + app1 + jpeg[2:]


@pytest.mark.parametrize("orientation", [3, 6, 8])
def test_exif_orientation_is_not_applied(folder, tmp_path, orientation):
    """The intrinsics are those of the pixels as stored: imread turned a JPEG by its EXIF
    orientation (a quarter turn: size_mismatch; a half turn: a pose turned 180 deg)."""
    d, _ = folder
    ok, jpeg = cv2.imencode(".jpg", cv2.imread(str(d / "image-4.png")),
                            [cv2.IMWRITE_JPEG_QUALITY, 98])
    plain, turned = tmp_path / "plain.jpg", tmp_path / "turned.jpg"
    plain.write_bytes(jpeg.tobytes())
    turned.write_bytes(with_exif_orientation(jpeg.tobytes(), orientation))
    # what OpenCV does unasked
    assert not np.array_equal(cv2.imread(str(turned)), cv2.imread(str(plain)))
    args = (d / "camera.json", d / "target.json")
    assert detect.detect_target(turned, *args).pose == detect.detect_target(plain, *args).pose
    np.testing.assert_array_equal(detect.read_gray(turned), detect.read_gray(plain))


def damaged(data, how):
    if how == "cut":  # the board's rows are in the first half of the file
        return data[:len(data) * 3 // 4]
    i = len(data) // 2  # a bit flipped in the pixels' data
    return data[:i] + bytes([data[i] ^ 0x10]) + data[i + 1:]


@pytest.mark.parametrize("ext, how, words", [
    ("jpg", "cut", "it ends before its end-of-image marker"),
    ("png", "cut", "it ends before its IEND chunk"),
    ("png", "flip", "the CRC of its 'IDAT' chunk at byte "),
])
def test_a_truncated_image_is_skipped(folder, baseline, tmp_path, ext, how, words):
    """OpenCV's imread decodes what there is of a JPEG cut short (a copy interrupted)
    and fills the rest with grey: the pose of a board half seen, or "target not
    found" for the wrong reason."""
    d, _ = folder
    work = copy_folder(d, tmp_path)
    robot = (d / "robot.txt").read_text()
    (work / "robot.txt").write_text(robot.replace("image-3.png", f"image-3.{ext}"))
    ok, data = cv2.imencode(f".{ext}", cv2.imread(str(d / "image-3.png")))
    (work / "image-3.png").unlink()
    (work / f"image-3.{ext}").write_bytes(damaged(data.tobytes(), how))
    rc, out, err = run(work, check_rc=0)
    assert out == without(baseline, "image-3.png")
    assert err.startswith(f"axxb-detect: image-3.{ext}: truncated or corrupt: {words}"), err
    assert err.splitlines()[0].endswith("; skipped") and len(err.splitlines()) == 2


def test_what_follows_a_jpegs_end_is_not_read(folder, tmp_path):
    """Padding or a camera's trailer after the end-of-image marker; a thumbnail's own
    markers inside its EXIF segment."""
    d, _ = folder
    ok, jpeg = cv2.imencode(".jpg", cv2.imread(str(d / "image-3.png")))
    jpeg = jpeg.tobytes()
    thumb = cv2.imencode(".jpg", np.zeros((8, 8), np.uint8))[1].tobytes()
    app1 = b"\xff\xe1" + (2 + len(thumb)).to_bytes(2, "big") + thumb  # not EXIF: skipped
    args = (d / "camera.json", d / "target.json")
    ref = detect.detect_target(jpeg_file(tmp_path, "plain.jpg", jpeg), *args).pose
    for data in (jpeg + b"\x00" * 100, jpeg + b"trailer", jpeg[:2] + app1 + jpeg[2:]):
        assert detect.detect_target(jpeg_file(tmp_path, "x.jpg", data), *args).pose == ref


def jpeg_file(tmp_path, name, data):
    (tmp_path / name).write_bytes(data)
    return tmp_path / name


def test_target_not_found(folder, baseline, tmp_path):
    d, _ = folder
    work = copy_folder(d, tmp_path)
    cv2.imwrite(str(work / "image-5.png"), np.full((dr.H, dr.W), 90, np.uint8))
    rc, out, err = run(work, check_rc=0)
    assert out == without(baseline, "image-5.png")
    assert "image-5.png: target not found (chessboard 9x6 inner corners" in err


def test_robot_line_with_no_image(folder, baseline, tmp_path):
    d, _ = folder
    work = copy_folder(d, tmp_path)
    robot = (d / "robot.txt").read_text().splitlines(keepends=True)
    robot.insert(4, "image-99.png 0.1 0.2 0.3 0 0 0 1\n")  # a line with no image file
    (work / "robot.txt").write_text("".join(robot))
    rc, out, err = run(work, check_rc=0)
    assert out == baseline  # exactly the run without that line
    assert "robot.txt:5: image-99.png: no such image file (image-99.png); line skipped" in err


def test_robot_line_whose_image_is_not_given(folder, baseline):
    d, _ = folder
    files = [f"image-{i}.png" for i in range(1, N_IMAGES + 1) if i != 2]
    rc, out, err = run(d, *files, check_rc=0)
    assert out == without(baseline, "image-2.png")
    assert "robot.txt:3: image-2.png: not among the images given; line skipped" in err


def test_images_of_one_file_name_are_said_by_path(folder, baseline, tmp_path):
    """Two images given named image-4.png: the line naming it by that name alone matched
    neither, and said "not among the images given"; the images, "no line names them"."""
    d, _ = folder
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    shutil.copy(d / "image-4.png", a), shutil.copy(d / "image-4.png", b)
    others = [f"image-{i}.png" for i in range(1, N_IMAGES + 1) if i != 4]
    rc, out, err = run(d, *others, a / "image-4.png", b / "image-4.png", check_rc=0)
    assert out == without(baseline, "image-4.png")
    pa, pb = a / "image-4.png", b / "image-4.png"
    assert err.splitlines() == [
        f"axxb-detect: {p}: robot.txt:5 names it by its file name only, which other images "
        "given have too; skipped" for p in (pa, pb)] + [
        f"axxb-detect: robot.txt:5: image-4.png: 2 of the images given have this file name "
        f"({pa}, {pb}): name it by its path; line skipped",
        "axxb-detect: 7 samples written, 3 skipped"]
    # named by a path, one of them is read, and the other is named by no line
    robot = (d / "robot.txt").read_text().replace("image-4.png", str(pa))
    (tmp_path / "robot.txt").write_text(robot)
    rc, out, err = run(d, *others, pa, pb, robot=tmp_path / "robot.txt", check_rc=0)
    assert out == baseline.replace("image=image-4.png", f"image={pa}")
    assert err.splitlines() == [f"axxb-detect: {pb}: no line of {tmp_path / 'robot.txt'} "
                                "names this image; skipped",
                                "axxb-detect: 8 samples written, 1 skipped"]


def test_image_with_no_robot_line(folder, baseline, tmp_path):
    d, _ = folder
    extra = tmp_path / "extra.png"
    shutil.copy(d / "image-1.png", extra)
    rc, out, err = run(d, ".", extra, check_rc=0)
    assert out == baseline
    assert f"{extra}: no line of robot.txt names this image; skipped" in err


def test_image_beside_robot_with_no_robot_line(folder, baseline, tmp_path):
    """With no IMAGEs given, the folder of ROBOT's images (ROBOT's own here) is where
    an image no line names is: it was not said at all."""
    d, _ = folder
    work = copy_folder(d, tmp_path)
    shutil.copy(d / "image-1.png", work / "image-9.png")  # a line lost, say
    (work / "notes.txt").write_text("not an image")
    rc, out, err = run(work, check_rc=0)
    assert out == baseline
    assert err == ("axxb-detect: image-9.png: no line of robot.txt names this image; skipped\n"
                   "axxb-detect: 8 samples written, 1 skipped\n")
    # in a folder of its own, beside the images the lines name
    (work / "shots").mkdir()
    for f in work.glob("image-*.png"):
        f.rename(work / "shots" / f.name)
    robot = (d / "robot.txt").read_text().replace("image-", "shots/image-")
    (work / "robot.txt").write_text(robot)
    rc, out, err = run(work, check_rc=0)
    assert out == baseline.replace("image=image-", "image=shots/image-")
    assert err.startswith("axxb-detect: shots/image-9.png: no line of robot.txt names")
    dets = detect.detect_poses(work / "robot.txt", work / "camera.json", work / "target.json",
                               on_skip="skip")
    assert [(s.name, s.kind) for s in dets.skipped] == [(str(work / "shots" / "image-9.png"),
                                                         "no_robot_line")]


def test_bad_robot_lines(folder, baseline, tmp_path):
    d, _ = folder
    robot = (d / "robot.txt").read_text().splitlines(keepends=True)
    robot.insert(2, "image-1.png 0.1 0.2 0.3 0 0 1\n")           # a number short
    robot.insert(3, "image-7.png 0.1 0.2 zero 0 0 0 1\n")         # not a number
    robot.insert(4, "image-7.png 0.1 0.2 0.3 0 0 0 1.5\n")        # not a unit quaternion
    robot.append(robot[1])                                         # image-1.png again
    work = copy_folder(d, tmp_path)
    (work / "robot.txt").write_text("".join(robot))
    rc, out, err = run(work, check_rc=0)
    assert out == baseline
    r = "robot.txt"
    assert f"{r}:3: expected 8 fields (an image name, then x y z qx qy qz qw), found 7; " \
           "line skipped" in err
    assert f"{r}:4: field 4 is not a number: 'zero'; line skipped" in err
    assert f"{r}:5: quaternion norm 1.5 is not 1" in err
    assert f"{r}:{len(robot)}: image-1.png: named again (first on line 2); line skipped" in err


def test_over_the_reprojection_threshold(folder, baseline):
    d, _ = folder
    rms = {line.split("image=")[1].split()[0]: float(line.split("rms_px=")[1].split()[0])
           for line in sample_lines(baseline)}
    # between two of the values (as printed): about half the images are over it
    v = sorted(set(round(x, 3) for x in rms.values()))
    limit = (v[len(v) // 2 - 1] + v[len(v) // 2]) / 2
    rc, out, err = run(d, "--max-rms", limit, check_rc=0)
    expect = baseline
    for name, v in rms.items():
        if round(v, 3) > limit:
            expect = without(expect, name)
            assert f"{name}: reprojection RMS {v:.3f} px is over the limit of {limit:g} px" \
                in err
    assert out == expect and out != baseline


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full here")
def test_unwritable_output_is_said_without_a_traceback(folder):
    """The stream cannot be written (a full disk): one line naming why, exit 1."""
    d, _ = folder
    argv = [str(LAUNCHER), "--camera", "camera.json", "--target", "target.json",
            "--robot", "robot.txt"]
    env = dict(os.environ, AXXB_PYTHON=sys.executable)
    with open("/dev/full", "w") as full:
        p = subprocess.run(argv, cwd=d, stdout=full, stderr=subprocess.PIPE, text=True,
                           env=env, timeout=120)
    assert p.returncode == 1
    assert "Traceback" not in p.stderr
    assert "axxb-detect: cannot write the stream: No space left on device" in p.stderr


def launch(folder_path, **kw):
    """tools/axxb-detect in folder_path, its descriptors as kw says (subprocess.run's)."""
    argv = [str(LAUNCHER), "--camera", "camera.json", "--target", "target.json",
            "--robot", "robot.txt"]
    env = dict(os.environ, AXXB_PYTHON=sys.executable)
    return subprocess.run(argv, cwd=folder_path, env=env, timeout=120, **kw)


def test_a_reader_gone_ends_the_command_quietly(folder):
    """axxb-detect ... | head -1: exit 1 (the output could not be written), no word."""
    d, _ = folder
    r, w = os.pipe()
    os.close(r)  # the reader is gone before the first line
    try:
        p = launch(d, stdout=w, stderr=subprocess.PIPE, text=True)
    finally:
        os.close(w)
    assert (p.returncode, p.stderr) == (1, "")


def test_closed_descriptors_are_said_without_a_traceback(folder, baseline, tmp_path):
    """Started with >&- or 2>&- (sys.stdout or sys.stderr is None: an AttributeError at
    the first write, the stream cut short)."""
    d, _ = folder
    p = launch(d, stderr=subprocess.PIPE, text=True, preexec_fn=lambda: os.close(1))
    assert p.returncode == 1
    assert p.stderr == "axxb-detect: cannot write the stream: the standard output is closed\n"
    work = copy_folder(d, tmp_path)
    (work / "image-2.png").unlink()  # a message to write
    p = launch(work, stdout=subprocess.PIPE, text=True, preexec_fn=lambda: os.close(2))
    assert (p.returncode, p.stdout) == (0, without(baseline, "image-2.png"))


def test_no_sample_exits_1(folder, tmp_path):
    d, _ = folder
    (tmp_path / "robot.txt").write_text("image-1.png 0 0 0 0 0 0 1\n")
    rc, out, err = run(d, "--max-rms", "1e-9", robot=tmp_path / "robot.txt", check_rc=1)
    assert "no sample written" in err and sample_lines(out) == []


@pytest.mark.parametrize("which,content,words", [
    ("camera", None, "cannot read the camera file"),
    ("camera", '{"fx": 1}', "missing key"),
    # a traceback and exit 1 before the values were checked
    ("camera", '{"fx": 600, "fy": 600, "cx": 320, "cy": 240, "width": NaN}',
     "camera.json: width nan is not a whole number of pixels"),
    ("camera", '{"fx": 600, "fy": 600, "cx": 320, "cy": 240, "skew": "abc"}',
     "camera.json: skew 'abc': expected a finite number"),
    ("target", '{"type": "chessboard"}', "'inner_corners' is missing"),
    ("robot", None, "cannot read the robot file"),
])
def test_usage_errors_exit_2(folder, tmp_path, which, content, words):
    d, _ = folder
    p = tmp_path / f"{which}.json"
    if content is not None:
        p.write_text(content)
    rc, out, err = run(d, check_rc=2, **{which: p})
    assert words in err and out == "" and "Traceback" not in err


def test_bad_option_value_exits_2(folder):
    d, _ = folder
    rc, out, err = run(d, "--max-rms", "-1", check_rc=2)
    assert "argument --max-rms: -1 is not a finite number > 0" in err and out == ""
    rc, out, err = run(d, "--max-rms", "inf", check_rc=2)
    assert "argument --max-rms: inf is not a finite number > 0" in err and out == ""
    rc, out, err = run(d, "--max-rms", "1_5", check_rc=2)  # float() took it, as 15
    assert "argument --max-rms: '1_5' is not a number" in err and out == ""
    # the Python API refuses what the command refuses
    args = (d / "robot.txt", d / "camera.json", d / "target.json")
    for kw in ({"max_rms_px": float("inf")}, {"ambiguity_ratio": float("inf")},
               {"ambiguity_px": float("inf")}):
        with pytest.raises(axxb.ConfigError, match="expected a finite number"):
            detect.detect_poses(*args, **kw)


def test_help_version_and_progress(folder, baseline):
    d, _ = folder
    rc, out, err = run(d, "--help", check_rc=0)
    assert "examples:" in out and "exit status:" in out and "| axxb" in out
    rc, out, _ = run(d, "--version", check_rc=0)
    assert out.startswith("axxb-detect (axxb ")
    rc, out, err = run(d, "--progress", check_rc=0)
    assert out == baseline
    assert f"axxb-detect: {N_IMAGES}/{N_IMAGES} robot lines, {N_IMAGES} samples, 0 skipped" \
        in err and err.endswith("\n")
    assert "\r" not in err  # stderr is a pipe: whole lines, no redraws
    rc, out, err = run(d, "--mount", "eye-to-hand", check_rc=0)
    assert "\n# mount: eye-to-hand\n" in out


def test_progress_redraws_in_place_only_on_a_terminal():
    import io

    from axxb.detect import _Progress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    for err, tty in ((Terminal(), True), (io.StringIO(), False)):
        p = _Progress(True, 3, err)
        p.done = p.written = 1
        p.tick(force=True)
        p.brk()
        text = err.getvalue()
        assert text.startswith("\r") == tty and text.endswith("\n")
        assert text.count("\n") == 1 and "1/3 robot lines, 1 samples, 0 skipped" in text


def test_installed_command(folder, baseline):
    exe = Path(sys.executable).parent / "axxb-detect"
    if not exe.exists():
        pytest.skip("axxb-detect is not installed with this interpreter (make venv)")
    d, _ = folder
    p = subprocess.run([str(exe), "--camera", "camera.json", "--target", "target.json",
                        "--robot", "robot.txt"], cwd=d, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0 and p.stdout == baseline


def copy_folder(src, dst):
    for p in src.iterdir():
        shutil.copy(p, dst / p.name)
    return dst


def test_time_stamps_come_from_the_names(folder, tmp_path):
    d, _ = folder
    work = copy_folder(d, tmp_path)
    shutil.copy(work / "image-1.png", work / "left.png")
    robot = (d / "robot.txt").read_text().splitlines()
    (work / "r.txt").write_text(robot[1].replace("image-1.png", "left.png") + "\n"
                                + robot[7] + "\n")
    # (the folder's other images are skipped: no line of r.txt names them)
    dets = detect.detect_poses(work / "r.txt", work / "camera.json", work / "target.json",
                               on_skip="skip")
    assert [x.t for x in dets] == [1.0, 7.0]  # no digits: the robot line's index
    dets = detect.detect_poses(work / "r.txt", work / "camera.json", work / "target.json",
                               time="index", on_skip="skip")
    assert [x.t for x in dets] == [1.0, 2.0]


@pytest.mark.parametrize("damage", ["bad-line", "no-image", "unreadable", "not-found"])
def test_time_index_does_not_depend_on_other_lines_being_skipped(folder, tmp_path, damage):
    """t is the robot line's index among ROBOT's pose lines: a malformed line counts, as
    a line whose image is missing does. Not counted, it moved every later t by one."""
    d, _ = folder
    rc, base, err = run(d, "--time", "index", check_rc=0)
    work = copy_folder(d, tmp_path)
    robot = (d / "robot.txt").read_text()
    if damage == "bad-line":
        line = next(x for x in robot.splitlines() if x.startswith("image-3.png"))
        robot = robot.replace(line, line.rsplit(" ", 1)[0])  # a number short
    elif damage == "no-image":
        (work / "image-3.png").unlink()
    elif damage == "unreadable":
        (work / "image-3.png").write_bytes(b"not an image")
    else:
        cv2.imwrite(str(work / "image-3.png"), np.full((dr.H, dr.W), 90, np.uint8))
    (work / "robot.txt").write_text(robot)
    rc, out, err = run(work, "--time", "index", check_rc=0)
    assert out == without(base, "image-3.png") and out != base
    assert [float(x.split()[0]) for x in sample_lines(out)] == [1, 2, 4, 5, 6, 7, 8]
    # of a malformed line, its image is said too: no line read names it
    said = err.splitlines()
    assert said[-1].endswith(" skipped") and len(said) == (3 if damage == "bad-line" else 2)
    assert all("image-3.png" in x or "robot.txt:4:" in x for x in said[:-1]), err


def test_an_ambiguous_pose_kept_is_warned_of_as_the_command_says_it(folder, baseline):
    """DetectWarning said it was issued for an ambiguous pose kept; only the command
    said anything of it. Every pose with a second solution is flagged here."""
    d, _ = folder
    rc, out, err = run(d, "--ambiguity-px", "1e9", check_rc=0)
    said = [x for x in err.splitlines() if "ambiguous pose" in x]
    assert said and len(said) == out.count(" ambiguous\n")
    args = (d / "robot.txt", d / "camera.json", d / "target.json")
    with pytest.warns(detect.DetectWarning) as w:
        dets = detect.detect_poses(*args, ambiguity_px=1e9)
    assert [str(x.message).replace(f"{d}{os.sep}", "") for x in w] == said  # cwd d there
    assert {x.message.kind for x in w} == {"ambiguous"} and w[0].filename == __file__
    assert not dets.skipped and len(dets) == N_IMAGES
    for on_skip in ("skip", "raise", lambda s: None):  # nothing skipped: nothing said
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            detect.detect_poses(*args, ambiguity_px=1e9, on_skip=on_skip)


def test_api_skips_warn_raise_or_call(folder, tmp_path):
    d, _ = folder
    work = copy_folder(d, tmp_path)
    (work / "image-2.png").write_bytes(b"junk")
    args = (work / "robot.txt", work / "camera.json", work / "target.json")
    with pytest.warns(detect.DetectWarning, match=r"image-2.png: cannot read the image") as w:
        dets = detect.detect_poses(*args)
    assert w[0].filename == __file__  # the user's call, not a line inside the package
    assert len(dets) == N_IMAGES - 1
    assert [(s.kind, s.robot_line) for s in dets.skipped] == [("unreadable", 3)]
    seen = []
    detect.detect_poses(*args, on_skip=seen.append)
    assert seen == dets.skipped
    with pytest.raises(detect.ImageError) as e:
        detect.detect_poses(*args, on_skip="raise")
    assert e.value.kind == "unreadable" and isinstance(e.value, axxb.Error)
    with pytest.raises(axxb.ConfigError):
        detect.detect_poses(*args, on_skip="ignore")


# Each was taken as given before: quat_tol=-1 or NaN refused every robot line with a
# nonsense reason, "1e-3" was a TypeError, True was 1 px, and a numpy scalar a
# ConfigError. The package's own checks now (Calibrator's keywords, check_quat_tol).
@pytest.mark.parametrize("kw", [
    {"quat_tol": -1.0}, {"quat_tol": float("nan")}, {"quat_tol": "1e-3"},
    {"quat_tol": True}, {"max_rms_px": True}, {"max_rms_px": 0}, {"max_rms_px": "2"},
    {"max_rms_px": float("nan")}, {"ambiguity_ratio": 0.5}, {"ambiguity_ratio": np.nan},
    {"ambiguity_ratio": np.bool_(True)}, {"ambiguity_px": -0.1}, {"ambiguity_px": None},
    {"reject_ambiguous": "no"}, {"reject_ambiguous": 1}, {"time": ["name"]},
    {"mount": ["eye-in-hand"]},
], ids=repr)
def test_bad_numeric_options_are_config_errors(folder, kw):
    d, _ = folder
    args = (d / "robot.txt", d / "camera.json", d / "target.json")
    (key, value), = kw.items()
    with pytest.raises(axxb.ConfigError) as e:
        detect.detect_poses(*args, **kw)
    assert e.value.argument == key and str(e.value).startswith(f"{key}=")
    if key != "mount":  # not an option of iter_detections
        with pytest.raises(axxb.ConfigError):
            next(detect.iter_detections(*args, **kw))


def test_numpy_scalars_are_numbers(folder, baseline):
    d, _ = folder
    args = (d / "robot.txt", d / "camera.json", d / "target.json")
    dets = detect.detect_poses(*args, max_rms_px=np.float32(1.0), ambiguity_ratio=np.float32(2),
                               ambiguity_px=np.int64(0), quat_tol=np.float64(1e-3),
                               reject_ambiguous=np.bool_(False), on_skip="raise")
    assert sample_lines("\n".join(dets.lines())) == sample_lines(baseline)
    with pytest.raises(axxb.ConfigError, match="ambiguity_ratio"):
        detect.detect_target(d / "image-1.png", detect.load_camera(d / "camera.json"),
                             detect.load_target(TARGET), ambiguity_ratio=-1)


def test_detect_target_takes_what_detect_poses_takes(folder, baseline):
    """Paths and mappings for the camera and the target (they were an AttributeError),
    each the same pose as the loaded objects give."""
    d, _ = folder
    cam_json = json.loads((d / "camera.json").read_text())
    ref = detect.detect_target(d / "image-1.png", detect.load_camera(d / "camera.json"),
                               detect.load_target(TARGET))
    for camera, target in [(d / "camera.json", d / "target.json"),
                           (str(d / "camera.json"), json.dumps(TARGET)),
                           (cam_json, TARGET)]:
        p = detect.detect_target(str(d / "image-1.png"), camera, target)
        assert p.pose == ref.pose and p.rms_px == ref.rms_px
    with pytest.raises(detect.InputFileError, match="<camera>: missing key 'cy'"):
        detect.detect_target(d / "image-1.png", {"fx": 1, "fy": 1, "cx": 1}, TARGET)
    dets = detect.detect_poses(d / "robot.txt", cam_json, TARGET, on_skip="raise")
    assert sample_lines("\n".join(dets.lines())) == sample_lines(baseline)
    assert "# camera <camera>: fx 600" in dets.header[1]
