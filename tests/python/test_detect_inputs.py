"""axxb.detect's readers: intrinsics (axxb JSON, OpenCV FileStorage, ROS camera_info),
targets (the JSON schema) and the robot log."""
import json
import re

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

import axxb  # noqa: E402
from axxb import detect  # noqa: E402
from axxb._detect_inputs import parse_robot_line, parse_yaml  # noqa: E402

K = np.array([[605.1, 0.0, 325.5], [0.0, 604.8, 244.9], [0.0, 0.0, 1.0]])
D5 = [0.1, -0.2, 0.001, 0.002, 0.0]


def check(cam, dist=D5, size=(640, 480)):
    np.testing.assert_array_equal(cam.K, K)
    np.testing.assert_array_equal(cam.dist, np.array(dist, dtype=float))
    assert (cam.width, cam.height) == size


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_axxb_json(tmp_path):
    p = write(tmp_path, "camera.json", json.dumps({
        "model": "pinhole", "width": 640, "height": 480, "fx": 605.1, "fy": 604.8,
        "cx": 325.5, "cy": 244.9, "dist": D5}))
    check(detect.load_camera(p))
    # dist, size and model are optional
    q = write(tmp_path, "c2.json", '{"fx": 605.1, "fy": 604.8, "cx": 325.5, "cy": 244.9}')
    check(detect.load_camera(q), dist=[], size=(None, None))


@pytest.mark.parametrize("ext", ["yaml", "xml", "json"])
def test_opencv_filestorage(tmp_path, ext):
    """As OpenCV's calibration sample writes it (cv2.FileStorage itself writes here)."""
    path = str(tmp_path / f"calib.{ext}")
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 640)
    fs.write("image_height", 480)
    fs.write("camera_matrix", K)
    fs.write("distortion_coefficients", np.array(D5).reshape(5, 1))
    fs.write("avg_reprojection_error", 0.3)
    fs.release()
    check(detect.load_camera(path))


ROS_CALIBRATION = """\
image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [605.1, 0, 325.5,
         0, 604.8, 244.9,
         0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.1, -0.2, 0.001, 0.002, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [600, 0, 320, 0, 0, 600, 240, 0, 0, 0, 1, 0]
"""

ROS1_ECHO = """\
header:
  seq: 0
  stamp:
    secs: 0
    nsecs: 0
  frame_id: "camera_color_optical_frame"   # a comment
height: 480
width: 640
distortion_model: "plumb_bob"
D: [0.1, -0.2, 0.001, 0.002, 0.0]
K: [605.1, 0.0, 325.5, 0.0, 604.8, 244.9, 0.0, 0.0, 1.0]
R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
P: [600.0, 0.0, 320.0, 0.0, 0.0, 600.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0]
binning_x: 0
binning_y: 0
roi:
  x_offset: 0
  y_offset: 0
  height: 0
  width: 0
  do_rectify: False
---
"""

ROS2_ECHO = """\
header:
  stamp:
    sec: 1700000000
    nanosec: 12
  frame_id: camera
height: 480
width: 640
distortion_model: plumb_bob
d:
- 0.1
- -0.2
- 0.001
- 0.002
- 0.0
k:
- 605.1
- 0.0
- 325.5
- 0.0
- 604.8
- 244.9
- 0.0
- 0.0
- 1.0
r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
binning_x: 0
roi:
  x_offset: 0
  do_rectify: false
---
"""


@pytest.mark.parametrize("text", [ROS_CALIBRATION, ROS1_ECHO, ROS2_ECHO],
                         ids=["calibration-file", "ros1-echo", "ros2-echo"])
def test_ros_camera_info(tmp_path, text):
    check(detect.load_camera(write(tmp_path, "camera_info.yaml", text)))


def test_ros_rational_polynomial_has_eight_terms(tmp_path):
    text = ROS1_ECHO.replace('"plumb_bob"', "rational_polynomial").replace(
        "D: [0.1, -0.2, 0.001, 0.002, 0.0]", "D: [0.1, -0.2, 0.001, 0.002, 0.0, 0.01, 0.0, 0.0]")
    cam = detect.load_camera(write(tmp_path, "c.yaml", text))
    assert cam.dist.size == 8


@pytest.mark.parametrize("text,words", [
    (ROS1_ECHO.replace('"plumb_bob"', "equidistant"), "fisheye"),
    (ROS1_ECHO.replace("D: [0.1, -0.2, 0.001, 0.002, 0.0]", "D: [0.1, 0.2, 0.3]"),
     "3 distortion coefficients"),
    (ROS1_ECHO.replace("K: [605.1", "K: [-605.1"), "fx and fy must be > 0"),
    (ROS1_ECHO.replace("K: [605.1, 0.0,", "K: [605.1,"), "8 numbers, expected 9"),
    ("focal: 600\n", "no intrinsics found"),
    ("a: [1, 2\n", "unclosed"),
    ('{"fx": 600, "fy": 600, "cx": 320}', "missing key 'cy'"),
    ('{"fx": 600, "fy": 600, "cx": 320, "cy": 240, "model": "fisheye"}', "not supported"),
    ('{"fx": 600, "fy": 600, "cx": 320, "cy": 240, "dist": [NaN]}', "NaN"),
    ('{"fx": 600, ', "invalid JSON"),
    # deeper than Python's stack: a RecursionError traceback before
    ('{"fx": ' + "[" * 100000 + "]" * 100000 + "}", "invalid JSON: nested too deeply"),
    ("K: " + "[" * 100000 + "]" * 100000 + "\n", "YAML: nested too deeply"),
])
def test_bad_intrinsics_are_refused_by_name(tmp_path, text, words):
    p = write(tmp_path, "bad.yaml", text)
    with pytest.raises(detect.InputFileError) as e:
        detect.load_camera(p)
    assert str(p) in str(e.value) and words in str(e.value)
    assert isinstance(e.value, axxb.Error) and isinstance(e.value, ValueError)


@pytest.mark.parametrize("text", [
    "K: [600, 0, 320, 0, 600, 240, 0, 0, 1}\n",
    "K: {a: 1, b: 2]\n",
    "K: [1, [2, 3}, 4]\n",
    "K: {a: ]}\n",
    "K: [1, 2,\n   3}\n",
])
def test_a_mismatched_bracket_in_yaml_is_refused(tmp_path, text):
    """A '[' closed by '}' (or the reverse) read an empty item at the closer forever, the
    list growing without bound."""
    p = write(tmp_path, "bad.yaml", text)
    out = load_camera_in_child(p, 60)
    assert out.startswith(f"{p}:1: cannot read it as YAML: mismatched bracket: the "), out
    assert "is closed by" in out


def load_camera_in_child(path, timeout):
    """The InputFileError of load_camera(path), read in a child with a time and memory
    limit, so that a reader that hangs fails the test rather than the run."""
    import subprocess
    import sys

    code = ("import sys\nfrom axxb import detect\ntry:\n    detect.load_camera(sys.argv[1])\n"
            "except detect.InputFileError as e:\n    print(e)\n")
    def limit():  # a reader that loops may also grow by gigabytes in seconds
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))

    return subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                          text=True, timeout=timeout, preexec_fn=limit).stdout


@pytest.mark.parametrize("text, words", [
    # a flow list over 100,000 lines: was scanned whole at each line (45 s for 20,000)
    ("K: [\n" + "   1,\n" * 100_000 + "  ]\n", "K: 100000 numbers, expected 9"),
    ("K: [\n" + "   1,\n" * 100_000, "1: cannot read it as YAML: unclosed '['"),
    # a key's regex backtracked quadratically over a long line without a colon
    ("a" + " " * 300_000 + "b\n", "1: cannot read it as YAML: expected 'key: value', found "),
], ids=["long-flow", "unclosed-long-flow", "long-line"])  # not the texts: the child's
# environment has the test's id (PYTEST_CURRENT_TEST), and exec refuses one that long
def test_long_yaml_is_read_in_linear_time(tmp_path, text, words):
    p = write(tmp_path, "long.yaml", text)
    out = load_camera_in_child(p, 30)
    assert f"{p}:" in out and words in out, out[:200]


AXXB_JSON = '{"fx": 605.1, "fy": 604.8, "cx": 325.5, "cy": 244.9, '


@pytest.mark.parametrize("text, words", [
    (AXXB_JSON + '"dist_coeffs": [0.1, -0.2, 0.001, 0.002, 0]}',
     "unknown key 'dist_coeffs' for axxb's camera JSON (expected fx, fy, cx, cy, model, "
     "width, height, dist, distortion, skew; free text: description, comment, name)"),
    (AXXB_JSON + '"D": [0.1, -0.2, 0, 0], "k1": 0.1, "dist": []}', "unknown keys 'D', 'k1' "),
    (AXXB_JSON + '"dist": [], "distortion": [0.1, -0.2, 0, 0]}',
     "distortion given as 'dist', 'distortion': this layout reads one of dist, distortion"),
    (AXXB_JSON + '"name": 3}', "name 3: expected text"),
    # OpenCV's and ROS's layouts have other keys beside: a distortion misnamed is refused
    ("%YAML:1.0\ncamera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
     "  data: [605.1, 0, 325.5, 0, 604.8, 244.9, 0, 0, 1]\ndistCoeffs: [0.1, -0.2, 0, 0]\n",
     "distortion given as 'distCoeffs': this layout reads one of distortion_coefficients, "
     "dist_coeffs"),
    (ROS1_ECHO.replace("D: [", "distortion: ["), "distortion given as 'distortion': this "
                                                 "layout reads one of D, d"),
    (ROS_CALIBRATION + "dist_coeffs: [0, 0, 0, 0]\n",
     "distortion given as 'distortion_coefficients', 'dist_coeffs'"),
    # what OpenCV's calibration sample writes for a fisheye camera: its 4 terms are not
    # OpenCV's pinhole k1 k2 p1 p2
    (ROS_CALIBRATION + "fisheye_model: 1\n", "fisheye_model 1: fisheye intrinsics are not "
                                              "supported"),
], ids=["misnamed", "two-unknown", "dist-twice", "free-text", "opencv-misnamed",
        "ros-misnamed", "ros-twice", "fisheye"])
def test_camera_keys_that_would_be_dropped_are_refused(tmp_path, text, words):
    """A misnamed distortion was dropped without a word: a camera without distortion."""
    p = write(tmp_path, "camera.yaml" if text.startswith("%") else "camera.json", text)
    with pytest.raises(detect.InputFileError) as e:
        detect.load_camera(p)
    assert str(e.value).startswith(f"{p}: ") and words in str(e.value), str(e.value)


def test_camera_keys_of_free_text_and_other_names():
    cam = detect.load_camera(dict(json.loads(AXXB_JSON + '"dist": []}'), comment="lab",
                                  description="left", name="cam0"))
    assert cam.dist.size == 0
    cam = detect.load_camera(dict(json.loads(AXXB_JSON + '"distortion": [0.1, -0.2, 0, 0]}')))
    assert cam.dist.tolist() == [0.1, -0.2, 0, 0]
    cam = detect.load_camera({"camera_matrix": K, "dist_coeffs": D5, "fisheye_model": 0,
                              "working_distance": 0.5, "distortion_model": "plumb_bob"})
    assert cam.dist.tolist() == D5
    for other in ("D", "distortion", "Distortion_Coefficients", "camera_dist_coefs",
                  "distortion_params"):
        with pytest.raises(detect.InputFileError, match=f"distortion given as '{other}'"):
            detect.load_camera({"camera_matrix": K, other: D5})


def test_skew_is_read_and_shown(tmp_path):
    p = write(tmp_path, "camera.json", json.dumps(dict(GOOD_JSON, skew=1.5)))
    cam = detect.load_camera(p)
    assert cam.K[0, 1] == 1.5
    tgt = detect.load_target({"type": "chessboard", "inner_corners": [9, 6], "square_m": 0.02})
    assert "cy 244.9 skew 1.5, 5 distortion terms" in detect.stream_header(cam, tgt)[1]
    plain = detect.load_camera(write(tmp_path, "c0.json", json.dumps(GOOD_JSON)))
    assert "cy 244.9, 5 distortion terms" in detect.stream_header(plain, tgt)[1]


GOOD_JSON = {"model": "pinhole", "width": 640, "height": 480, "fx": 605.1, "fy": 604.8,
             "cx": 325.5, "cy": 244.9, "dist": D5}


# Each of these crashed (ValueError, OverflowError, TypeError) or was read as something
# else (true as 1, "607" parsed) before the values were checked key by key.
@pytest.mark.parametrize("key,text,words", [
    ("width", "NaN", "width nan is not a whole number"),
    ("width", "1e400", "width inf is not a whole number"),
    ("height", "Infinity", "height inf is not a whole number"),
    ("width", "true", "width True is not a whole number"),
    ("width", '"640"', "width '640' is not a whole number"),
    ("width", "1e12", "width 1000000000000.0 is not a whole number"),
    ("skew", '"abc"', "skew 'abc': expected a finite number"),
    ("skew", "null", "skew None: expected a finite number"),
    ("skew", "1e400", "skew inf: expected a finite number"),
    ("fx", "true", "fx True: expected a finite number"),
    ("fy", '"604.8"', "fy '604.8': expected a finite number"),
    ("cx", "[325.5]", "cx [325.5]: expected a finite number"),
    ("dist", '"abc"', "dist 'abc': expected a list of numbers"),
    ("dist", "[0.1, true, 0, 0]", "dist holds True"),
    ("dist", "[[0.1, 0], [0, 0]]", "dist: expected a flat list"),
    ("dist", "[0.1, 1e400, 0, 0]", "dist holds NaN or infinity"),
])
def test_bad_camera_values_name_the_file_and_the_key(tmp_path, key, text, words):
    base = json.dumps({k: v for k, v in GOOD_JSON.items() if k != key})
    p = write(tmp_path, "camera.json", base[:-1] + f', "{key}": {text}' + "}")
    with pytest.raises(detect.InputFileError) as e:
        detect.load_camera(p)
    assert str(e.value) == f"{p}: " + e.value.reason and words in e.value.reason


@pytest.mark.parametrize("old,new,words", [
    ("K: [605.1,", "K: [true,", "K holds True"),
    ("K: [605.1,", "K: [.nan,", "K holds '.nan'"),
    ("width: 640", "width: .inf", "width '.inf' is not a whole number"),
    ("D: [0.1,", "D: [null,", "D holds None"),
])
def test_bad_camera_info_values_name_the_key(tmp_path, old, new, words):
    p = write(tmp_path, "camera_info.yaml", ROS1_ECHO.replace(old, new, 1))
    with pytest.raises(detect.InputFileError) as e:
        detect.load_camera(p)
    assert str(p) in str(e.value) and words in str(e.value)


def test_missing_camera_file(tmp_path):
    with pytest.raises(detect.InputFileError, match="cannot read the camera file"):
        detect.load_camera(tmp_path / "nope.json")


def test_yaml_subset():
    assert parse_yaml("a: 1\nb:\n  c: [1, 2.5, 'x']\n  d: {e: 3, f: [4]}\ng:\n- 1\n- 2\n") == \
        {"a": 1, "b": {"c": [1, 2.5, "x"], "d": {"e": 3, "f": [4]}}, "g": [1, 2]}
    assert parse_yaml("%YAML:1.0\n---\nm: !!opencv-matrix\n  rows: 1\n  data: [1., 2.]\n") == \
        {"m": {"rows": 1, "data": [1.0, 2.0]}}
    assert parse_yaml("a: 'x # not a comment'  # a comment\nb: ~\nc: true\n") == \
        {"a": "x # not a comment", "b": None, "c": True}


TARGETS = [
    ({"type": "chessboard", "inner_corners": [9, 6], "square_m": 0.0262},
     "chessboard 9x6 inner corners, 0.0262 m squares"),
    ({"type": "charuco", "squares": [7, 5], "square_m": 0.04, "marker_m": 0.03,
      "dictionary": "5x5_100"}, "ChArUco 7x5 squares, 0.04 m squares, 0.03 m markers, "
                                "DICT_5X5_100"),
    ({"type": "aruco", "dictionary": "DICT_4X4_50", "size_m": 0.05, "id": 7},
     "DICT_4X4_50 marker id 7, 0.05 m"),
    ({"type": "apriltag", "family": "tag36h11", "size_m": 0.048},
     "AprilTag 36h11 marker, 0.048 m"),
]


def test_free_text_keys():
    t = detect.load_target({"type": "chessboard", "inner_corners": [9, 6], "square_m": 0.02,
                            "description": "A4 print", "comment": "", "name": "board 1"})
    assert t.describe() == "chessboard 9x6 inner corners, 0.02 m squares"


def test_targets_at_the_dictionarys_limits():
    # the last id of a dictionary, and a board that uses every marker of it
    assert detect.load_target({"type": "aruco", "dictionary": "DICT_4X4_50", "size_m": 0.05,
                               "id": 49}).params["id"] == 49
    assert detect.load_target({"type": "charuco", "squares": [10, 10], "square_m": 0.04,
                               "marker_m": 0.03, "dictionary": "DICT_4X4_50"}).type == "charuco"


@pytest.mark.parametrize("d,described", TARGETS, ids=[t[0]["type"] for t in TARGETS])
def test_targets(tmp_path, d, described):
    p = write(tmp_path, "target.json", json.dumps(d))
    for src in (p, str(p), json.dumps(d), d):
        t = detect.load_target(src)
        assert t.type == d["type"] and t.describe() == described


def test_a_small_charuco_boards_min_corners_is_all_its_corners():
    t = detect.load_target({"type": "charuco", "squares": [3, 4], "square_m": 0.04,
                            "marker_m": 0.03, "dictionary": "DICT_4X4_50"})
    assert t.params["min_corners"] == 6
    t = detect.load_target({"type": "charuco", "squares": [3, 3], "square_m": 0.04,
                            "marker_m": 0.03, "dictionary": "DICT_4X4_50"})
    assert t.params["min_corners"] == 4


def test_chessboard_object_points():
    t = detect.load_target({"type": "chessboard", "inner_corners": [4, 3], "square_m": 0.5})
    np.testing.assert_array_equal(t.object_points, [[0.5 * c, 0.5 * r, 0] for r in range(3)
                                                    for c in range(4)])


@pytest.mark.parametrize("d,words", [
    ({"type": "circles"}, "type 'circles'"),
    ({"type": "chessboard", "inner_corners": [9, 6]}, "'square_m' is missing"),
    ({"type": "chessboard", "inner_corners": [9, 6], "square_m": 0.02, "square_size": 2},
     "unknown key 'square_size'"),
    ({"type": "chessboard", "inner_corners": [9], "square_m": 0.02}, "[COLS, ROWS]"),
    ({"type": "chessboard", "inner_corners": [9, 6], "square_m": -1}, "> 0"),
    ({"type": "chessboard", "inner_corners": [9, 6], "square_m": 0.02, "detector": "x"},
     "detector"),
    ({"type": "charuco", "squares": [7, 5], "square_m": 0.04, "marker_m": 0.05,
      "dictionary": "DICT_5X5_100"}, "smaller than square_m"),
    ({"type": "aruco", "dictionary": "DICT_9X9_1", "size_m": 0.05}, "unknown dictionary"),
    ({"type": "apriltag", "family": "41h12", "size_m": 0.05}, "family"),
    ({"type": "apriltag", "family": "36h11", "size_m": 0.05, "id": -2}, "id -2"),
    # never detectable, and accepted before
    ({"type": "chessboard", "inner_corners": [9, 6], "square_m": 0.02, "description": 5},
     "description 5: expected text"),
    ({"type": "chessboard", "inner_corners": [9, 6], "square_m": 0.02,
      "comment": {"square_m": 0.03}}, "comment {'square_m': 0.03}: expected text"),
    ({"type": "aruco", "dictionary": "DICT_4X4_50", "size_m": 0.05, "id": 50},
     "id 50: DICT_4X4_50 has ids 0 to 49"),
    ({"type": "apriltag", "family": "16h5", "size_m": 0.05, "id": 30},
     "id 30: DICT_APRILTAG_16h5 has ids 0 to 29"),
    ({"type": "charuco", "squares": [30, 30], "square_m": 0.04, "marker_m": 0.03,
      "dictionary": "DICT_4X4_50"}, "a 30x30 ChArUco board has 450 markers and DICT_4X4_50 "
                                    "only 50"),
    ({"type": "charuco", "squares": [11, 10], "square_m": 0.04, "marker_m": 0.03,
      "dictionary": "DICT_4X4_50"}, "has 55 markers"),
    # cv2.findChessboardCorners(SB) raised cv2.error ("Both width and height of the
    # pattern should have bigger than 2"), or could not parse the size
    ({"type": "chessboard", "inner_corners": [2, 6], "square_m": 0.02},
     "inner_corners [2, 6]: expected [COLS, ROWS], whole numbers from 3 to 2**31 - 1 "
     "(OpenCV's chessboard finders refuse 2 or fewer inner corners a side)"),
    ({"type": "chessboard", "inner_corners": [9, 1], "square_m": 0.02}, "inner_corners [9, 1]"),
    ({"type": "chessboard", "inner_corners": [9, 2 ** 31], "square_m": 0.02}, "from 3 to"),
    # a board that no image can give a pose of
    ({"type": "charuco", "squares": [2, 7], "square_m": 0.04, "marker_m": 0.03,
      "dictionary": "DICT_4X4_50"}, "squares [2, 7]: expected [COLS, ROWS], whole numbers "
                                    "from 3 to 2**31 - 1 (with 2 squares a side"),
    ({"type": "charuco", "squares": [3, 3], "square_m": 0.04, "marker_m": 0.03,
      "dictionary": "DICT_4X4_50", "min_corners": 6},
     "min_corners 6: expected a whole number from 4 to 4, the corners of a 3x3 board"),
])
def test_bad_targets(tmp_path, d, words):
    p = write(tmp_path, "target.json", json.dumps(d))
    with pytest.raises(detect.InputFileError) as e:
        detect.load_target(p)
    assert str(p) in str(e.value) and words in str(e.value)


def test_a_target_nested_too_deeply_is_refused_by_name(tmp_path):
    deep = '{"type": ' + "[" * 100000 + "]" * 100000 + "}"
    p = write(tmp_path, "target.json", deep)
    with pytest.raises(detect.InputFileError, match="target.json: invalid JSON: nested too"):
        detect.load_target(p)
    with pytest.raises(detect.InputFileError, match="invalid JSON: nested too deeply"):
        detect.load_target(deep)  # a JSON text


def test_robot_lines():
    assert parse_robot_line("# a comment") is None and parse_robot_line("   ") is None
    name, pose = parse_robot_line("img-1.png  0.1 0.2 0.3  0 0 0 1  # trailing")
    assert name == "img-1.png" and pose == (0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0)
    _, pose = parse_robot_line("a.png,1,2,3,0,0,0.7071,0.7071")  # 4 decimals: normalised
    assert abs(np.linalg.norm(pose[3:]) - 1) < 1e-15 and pose[5] == pose[6]
    _, pose = parse_robot_line("a.png 1 2 3 0 0 0.70710678 0.70710678")  # kept as written
    assert pose[5] == 0.70710678
    for line, words in [("a.png 1 2 3 0 0 0", r"found 7\Z"),
                        ("a.png 1 2 x 0 0 0 1", "field 4 is not a number"),
                        ("a.png 1 2 3 0 0 0 inf", "not finite"),
                        ("a.png 1 2 3 0 0 0 2", "quaternion norm 2")]:
        with pytest.raises(ValueError, match=words):
            parse_robot_line(line)


@pytest.mark.parametrize("tok", ["0_335091", "\u0661.\u0665", "\uff11", "1\x0c", "0x1p-2",
                                 "1e", "--1", "1.2.3", "e5", "."])
def test_a_robot_number_is_decimal_ascii(tok):
    """float() took the first four as numbers (0.335091, 1.5, 1, 1); build/axxb reads none
    of these."""
    with pytest.raises(ValueError, match=f"field 4 is not a number: {re.escape(repr(tok))}"):
        parse_robot_line(f"a.png 0.1 0.2 {tok} 0 0 0 1")


@pytest.mark.parametrize("tok, v", [("1", 1.0), ("+.5", 0.5), ("5.", 5.0), ("-2.5E-3", -2.5e-3),
                                    ("007", 7.0), ("1e+2", 100.0)])
def test_robot_numbers_in_every_decimal_form(tok, v):
    assert parse_robot_line(f"a.png 0.1 0.2 {tok} 0 0 0 1")[1][2] == v


@pytest.mark.parametrize("tok", ["inf", "-Infinity", "NaN", "1e999"])
def test_a_robot_number_must_be_finite(tok):
    with pytest.raises(ValueError, match=f"field 4 is not finite: {re.escape(repr(tok))}"):
        parse_robot_line(f"a.png 0.1 0.2 {tok} 0 0 0 1")


def test_read_robot(tmp_path):
    p = write(tmp_path, "robot.txt", "# header\nimage-1.png 0 0 0 0 0 0 1\n\n"
                                     "bad line\nimage-2.png 1 0 0 1 0 0 0\n")
    bad = []
    lines = detect.read_robot(p, on_bad_line=lambda no, why: bad.append((no, why)))
    # the bad line is the second pose line: image-2.png's index is as it were read
    assert [(r.name, r.line, r.index) for r in lines] == [("image-1.png", 2, 1),
                                                           ("image-2.png", 5, 3)]
    np.testing.assert_array_equal(lines[1].T_base_gripper, axxb.from_quat([1, 0, 0],
                                                                           [1, 0, 0, 0]))
    assert bad == [(4, "expected 8 fields (an image name, then x y z qx qy qz qw), found 2")]
    with pytest.raises(detect.InputFileError, match=r"robot.txt:4: expected 8 fields"):
        detect.read_robot(p)
    # a bad tolerance is the caller's error, not every line's (NaN refused them all)
    for tol in (-1.0, float("nan"), "1e-3", True):
        with pytest.raises(axxb.ConfigError, match="quat_tol"):
            detect.read_robot(p, quat_tol=tol)
        with pytest.raises(axxb.ConfigError, match="quat_tol"):
            parse_robot_line("a.png 1 2 3 0 0 0 1", tol)
    assert len(detect.read_robot(p, quat_tol=np.float32(1e-3), on_bad_line=print)) == 2
    # a zero quaternion is a bad line whatever the tolerance (at 1 it passed the norm
    # test, and its division by zero was a traceback)
    z = write(tmp_path, "zero.txt", "image-1.png 0 0 0 0 0 0 0\nimage-2.png 1 0 0 1 0 0 0\n")
    bad.clear()
    lines = detect.read_robot(z, quat_tol=1.5, on_bad_line=lambda no, why: bad.append((no, why)))
    assert [r.name for r in lines] == ["image-2.png"]
    assert bad == [(1, "quaternion is zero: is the line x y z qx qy qz qw?")]


def test_exported_at_the_top_and_loaded_lazily():
    import subprocess
    import sys

    code = ("import sys, axxb\n"
            "assert 'cv2' not in sys.modules and 'axxb.detect' not in sys.modules\n"
            "from axxb import detect_poses, DetectWarning\n"
            "assert detect_poses is axxb.detect.detect_poses\n"
            "assert issubclass(axxb.ImageError, axxb.Error)\n"
            "assert 'detect_poses' in dir(axxb) and 'detect_poses' in axxb.__all__\n"
            "assert 'cv2' not in sys.modules  # only a detection imports OpenCV\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    with pytest.raises(AttributeError):
        axxb.no_such_name  # noqa: B018


def test_a_camera_mapping_may_hold_numpy_arrays():
    """A program builds the mapping with arrays (K, D from cv2.calibrateCamera): read as
    the lists of a file are (D's `dist or []` was a bare ValueError, K's array "not a
    list of numbers")."""
    K = np.array([[600.0, 0, 320], [0, 610, 240], [0, 0, 1]])
    D = np.array([0.1, -0.05, 0.001, 0.002, 0.0])
    for d in ({"K": K, "D": D}, {"K": K.ravel(), "D": D.reshape(1, 5)},
              {"camera_matrix": {"rows": 3, "cols": 3, "data": K.ravel()},
               "distortion_coefficients": {"rows": 1, "cols": 5, "data": D}},
              {"fx": np.float64(600), "fy": 610, "cx": 320, "cy": 240, "dist": D}):
        cam = detect.load_camera(d)
        np.testing.assert_array_equal(cam.K, K)
        np.testing.assert_array_equal(np.ravel(cam.dist), D)


def test_a_matrix_mapping_must_have_the_rows_and_cols_it_says():
    """camera_matrix: {rows, cols, data}: rows and cols are checked against the data and
    against 3 x 3 (they were read and never looked at)."""
    data = [600, 0, 320, 0, 600, 240, 0, 0, 1]
    with pytest.raises(detect.InputFileError, match=r"camera_matrix: rows 2, cols 3 for 9 "
                                                     r"numbers, expected 3 x 3"):
        detect.load_camera({"camera_matrix": {"rows": 2, "cols": 3, "data": data}})
    with pytest.raises(detect.InputFileError, match=r"distortion_coefficients: rows 1, "
                                                     r"cols 4 for 5 numbers"):
        detect.load_camera({"camera_matrix": {"rows": 3, "cols": 3, "data": data},
                            "distortion_coefficients": {"rows": 1, "cols": 4,
                                                        "data": [0, 0, 0, 0, 0]}})


OPENCV_YAML = """\
%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 605.1, 0., 325.5, 0., 604.8, 244.9, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ 0.1, -0.2, 0.001, 0.002, 0. ]
"""

OPENCV_XML = """\
<?xml version="1.0"?>
<opencv_storage>
<image_width>640</image_width>
<image_height>480</image_height>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>605.1 0. 325.5 0. 604.8 244.9 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>5</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>0.1 -0.2 0.001 0.002 0.</data></distortion_coefficients>
</opencv_storage>
"""


def load_camera_in_a_child(path):
    """load_camera(path) in another Python: (returncode, what it printed), so that a
    crash of OpenCV's reader is a failed test, not a killed test run."""
    import subprocess
    import sys

    code = ("import sys\nfrom axxb import detect\ntry:\n    detect.load_camera(sys.argv[1])\n"
            "    print('OK')\nexcept detect.InputFileError as e:\n    print('IFE', e)\n")
    r = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                       text=True, timeout=120)
    return r.returncode, r.stdout + r.stderr


@pytest.mark.parametrize("name, text", [
    ("flow.yaml", "%YAML:1.0\nK: " + "[" * 50000 + "]" * 50000 + "\n"),  # crashed OpenCV
    ("mapflow.yaml", "%YAML:1.0\nK: " + '{"a":' * 50000 + "1" + "}" * 50000 + "\n"),
    ("deep.xml", '<?xml version="1.0"?>\n<opencv_storage>' + "<a>" * 100000 + "1"
     + "</a>" * 100000 + "</opencv_storage>\n"),
    ("mid.yaml", "%YAML:1.0\nK: " + "[" * 1500 + "]" * 1500 + "\n"),  # a RecursionError
    ("mid.xml", '<?xml version="1.0"?>\n<opencv_storage>' + "<a>" * 1500 + "1"
     + "</a>" * 1500 + "</opencv_storage>\n"),
], ids=["flow", "mapflow", "xml", "mid-flow", "mid-xml"])
def test_an_opencv_file_nested_too_deeply_is_refused_before_opencv_reads_it(
        tmp_path, name, text):
    p = write(tmp_path, name, text)
    rc, out = load_camera_in_a_child(p)
    assert rc == 0 and out.startswith("IFE") and f"{name}: nested too deeply" in out, out


def test_brackets_in_quotes_and_comments_are_no_nesting(tmp_path):
    deep = "[" * 100 + "{" * 100
    p = write(tmp_path, "calib.yaml", OPENCV_YAML + f'note: "{deep}"\n# {deep}\n'
              f"other: '{deep}'\n")
    check(detect.load_camera(p))
    q = write(tmp_path, "calib.xml", OPENCV_XML.replace(
        "<image_width>", "<!-- " + "<a>" * 100 + " -->\n<image_width>"))
    check(detect.load_camera(q))


@pytest.mark.parametrize("text, words", [
    ('{"type": ["chessboard"], "inner_corners": [9, 6], "square_m": 0.02}',
     "type ['chessboard']: expected one of"),  # was TypeError: unhashable
    ('{"type": {}}', "type {}: expected one of"),
    ('{"type": "chessboard", "inner_corners": [9, 6], "square_m": 1' + "0" * 400 + "}",
     "square_m 1000"),  # was OverflowError
    ('{"type": "aruco", "dictionary": "DICT_4X4_50", "size_m": 1' + "0" * 400 + "}",
     "size_m 1000"),
    ('{"type": "chessboard", "inner_corners": [9, 6], "square_m": 0.02, "name": 1'
     + "0" * 5000 + "}", "invalid JSON: Exceeds the limit (4300 digits)"),  # was ValueError
])
def test_a_target_out_of_pythons_reach_is_an_input_file_error(tmp_path, text, words):
    p = write(tmp_path, "target.json", text)
    with pytest.raises(detect.InputFileError) as e:
        detect.load_target(p)
    assert str(e.value).startswith(f"{p}: ") and words in str(e.value), str(e.value)


def test_a_camera_json_with_an_integer_of_5000_digits_is_an_input_file_error(tmp_path):
    p = write(tmp_path, "camera.json", '{"fx": 1' + "0" * 5000 + ', "fy": 1, "cx": 1, "cy": 1}')
    with pytest.raises(detect.InputFileError, match=r"camera.json: invalid JSON: Exceeds"):
        detect.load_camera(p)


MATRIX = ("camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
          "   data: [ 605.1, 0., 325.5, 0., 604.8, 244.9, 0., 0., 1. ]\n")


@pytest.mark.parametrize("new, words", [
    ("   rows: 3\n   cols: 3\n   dt: d\n   data: [1, 2, 3]\n",
     "camera_matrix: an opencv-matrix of rows 3, cols 3 for 3 numbers"),
    ("   dt: d\n   data: [ 605.1, 0., 325.5, 0., 604.8, 244.9, 0., 0., 1. ]\n",
     "camera_matrix: OpenCV cannot read the opencv-matrix ("),  # no rows, cols
    ("   rows: -3\n   cols: 3\n   dt: d\n   data: [ 605.1, 0., 325.5, 0., 604.8, 244.9, 0., "
     "0., 1. ]\n", "camera_matrix: OpenCV cannot read the opencv-matrix ("),
    ("   rows: 3\n   cols: 3\n   dt: xyz\n   data: [ 605.1, 0., 325.5, 0., 604.8, 244.9, 0., "
     "0., 1. ]\n", "camera_matrix: an opencv-matrix of dt 'xyz'"),
    ("   rows: 100000\n   cols: 100000\n   dt: d\n   data: [1]\n",
     "camera_matrix: an opencv-matrix of rows 100000, cols 100000 for 1 numbers"),
    ("   rows: 3\n   cols: 3\n   dt: d\n   data: abc\n",
     "camera_matrix: OpenCV cannot read the opencv-matrix ("),
])
def test_a_malformed_opencv_matrix_is_an_input_file_error(tmp_path, new, words):
    text = OPENCV_YAML.replace(MATRIX, "camera_matrix: !!opencv-matrix\n" + new)
    assert text != OPENCV_YAML
    p = write(tmp_path, "calib.yaml", text)
    with pytest.raises(detect.InputFileError) as e:
        detect.load_camera(p)
    msg = str(e.value)
    assert msg.startswith(f"{p}: ") and words in msg and "exception set" not in msg, msg


def test_a_malformed_opencv_matrix_under_another_key_or_in_xml_is_an_input_file_error(
        tmp_path):
    p = write(tmp_path, "calib.yaml", OPENCV_YAML + "extra:\n   m: !!opencv-matrix\n"
              "      rows: 2\n      cols: 2\n      dt: xyz\n      data: [1, 2, 3, 4]\n")
    with pytest.raises(detect.InputFileError, match=r"calib.yaml: extra.m: OpenCV cannot "
                                                    r"read the opencv-matrix \(Invalid"):
        detect.load_camera(p)
    q = write(tmp_path, "calib.xml", OPENCV_XML.replace("<rows>5</rows>", "<rows>-5</rows>"))
    with pytest.raises(detect.InputFileError, match=r"calib.xml: distortion_coefficients: "
                                                    r"OpenCV cannot read the opencv-matrix \("):
        detect.load_camera(q)


def test_opencvs_parse_error_is_shown_with_its_line(tmp_path):
    p = write(tmp_path, "j1.yaml", "%YAML:1.0\nimage_width: 640\nimage_height: 480\n"
              "camera_matrix: !!opencv-matrix\n   rows: 3\n  cols: [3\n")
    with pytest.raises(detect.InputFileError) as e:
        detect.load_camera(p)
    assert f"{p}: OpenCV FileStorage cannot read it ({p}(6): Incorrect indentation)" \
        == str(e.value), str(e.value)


@pytest.mark.parametrize("text", [OPENCV_YAML, OPENCV_XML], ids=["yaml", "xml"])
def test_a_nul_in_an_opencv_file_is_refused_not_a_truncated_file(tmp_path, text):
    # OpenCV's reader stopped at the NUL: the distortion after it was dropped
    cut = text.index("distortion_coefficients") - 1
    p = tmp_path / "calib.txt"
    p.write_bytes((text[:cut] + "\0" + text[cut:]).encode())
    with pytest.raises(detect.InputFileError, match=r"calib.txt:\d+: a NUL character"):
        detect.load_camera(p)


@pytest.mark.parametrize("text", [OPENCV_YAML, OPENCV_XML], ids=["yaml", "xml"])
def test_an_opencv_file_with_a_utf8_bom_is_read(tmp_path, text):
    p = tmp_path / "calib.txt"
    p.write_bytes(b"\xef\xbb\xbf" + text.encode())
    check(detect.load_camera(p))


def test_a_bracket_inside_a_plain_scalar_opens_no_flow(tmp_path):
    # the flow joiner took "cam[0" for an unclosed flow and swallowed every line after
    # it into that scalar: the distortion was dropped without a word (dist=[])
    text = ROS_CALIBRATION.replace("camera_name: narrow_stereo", "camera_name: cam[0")
    assert text != ROS_CALIBRATION
    check(detect.load_camera(write(tmp_path, "ost.yaml", text)))
    assert parse_yaml(text)["camera_name"] == "cam[0"
    echo = ROS1_ECHO.replace('frame_id: "camera_color_optical_frame"', "frame_id: cam{left")
    assert echo != ROS1_ECHO
    check(detect.load_camera(write(tmp_path, "info.yaml", echo)))
    assert parse_yaml("a: [1,\n  2]\nb: x]\n") == {"a": [1, 2], "b": "x]"}
    assert parse_yaml("- !!tag [1,\n  2]\n- b[0\n- 3\n") == [[1, 2], "b[0", 3]


CAMERA_JSON = ('{"fx": 605.1, "fy": 604.8, "cx": 325.5, "cy": 244.9, "width": 640, '
               '"height": 480, "dist": [0.1, -0.2, 0.001, 0.002, 0.0]}')


def test_a_duplicate_key_in_a_json_camera_or_target_is_refused(tmp_path):
    p = write(tmp_path, "camera.json", CAMERA_JSON[:-1] + ', "dist": []}')
    with pytest.raises(detect.InputFileError, match="camera.json: invalid JSON: duplicate "
                                                    "key 'dist'"):
        detect.load_camera(p)
    t = write(tmp_path, "target.json", '{"type": "chessboard", "inner_corners": [9, 6], '
              '"square_m": 0.02, "square_m": 0.03}')
    with pytest.raises(detect.InputFileError, match="target.json: invalid JSON: duplicate "
                                                    "key 'square_m'"):
        detect.load_target(t)


def test_a_duplicate_key_in_a_yaml_mapping_is_refused(tmp_path):
    text = ROS1_ECHO.replace("D: [", "D: []\nD: [")
    p = write(tmp_path, "info.yaml", text)
    with pytest.raises(detect.InputFileError, match=r"info.yaml:\d+: cannot read it as YAML: "
                                                    "duplicate key 'D'"):
        detect.load_camera(p)
    with pytest.raises(Exception, match="duplicate key 'a'"):
        parse_yaml("x: {a: 1, a: 2}\n")
    assert parse_yaml("x:\n  a: 1\ny:\n  a: 2\n") == {"x": {"a": 1}, "y": {"a": 2}}


@pytest.mark.parametrize("key", ["camera_matrix", "distortion_coefficients", "image_width"])
def test_a_duplicate_key_in_an_opencv_file_is_refused(tmp_path, key):
    # OpenCV's reader takes the first of two, json.loads and the YAML reader the last
    if key == "image_width":
        extra = "image_width: 320\n"
    else:
        block = OPENCV_YAML[OPENCV_YAML.index(key):]
        extra = block[:block.index("]") + 2]
    p = write(tmp_path, "calib.yaml", OPENCV_YAML + extra)
    with pytest.raises(detect.InputFileError, match=f"calib.yaml: duplicate key '{key}'"):
        detect.load_camera(p)


@pytest.mark.parametrize("add, both", [
    ("K: [605.1, 0, 325.5, 0, 604.8, 244.9, 0, 0, 1]\n", "camera_matrix and K"),
])
def test_a_calibration_file_with_two_layouts_is_refused(tmp_path, add, both):
    p = write(tmp_path, "ost.yaml", ROS_CALIBRATION + add)
    with pytest.raises(detect.InputFileError, match=f"ost.yaml: intrinsics given twice, as "
                                                    f"{both}"):
        detect.load_camera(p)


def test_a_camera_info_with_k_and_K_is_refused(tmp_path):
    p = write(tmp_path, "info.yaml", ROS1_ECHO.replace(
        "R: [", "k: [605.1, 0.0, 325.5, 0.0, 604.8, 244.9, 0.0, 0.0, 1.0]\nR: ["))
    with pytest.raises(detect.InputFileError, match="info.yaml: intrinsics given twice, as K "
                                                    "and k"):
        detect.load_camera(p)


@pytest.mark.parametrize("key", ["camera_matrix", "distortion_coefficients"])
@pytest.mark.parametrize("dt", ["u", "i", "s", "w", "c"])
def test_an_opencv_matrix_of_integers_is_refused(tmp_path, key, dt):
    # OpenCV converts the numbers to the type: camera_matrix dt u read 605.1 as 255
    block = OPENCV_YAML[OPENCV_YAML.index(key):]
    new = block.replace("dt: d", f"dt: {dt}", 1)
    p = write(tmp_path, "calib.yaml", OPENCV_YAML.replace(block, new))
    with pytest.raises(detect.InputFileError, match=f"calib.yaml: {key}: an opencv-matrix of "
                                                    f"dt '{dt}': its numbers would be rounded"):
        detect.load_camera(p)


def test_an_opencv_matrix_of_floats_and_one_of_integers_elsewhere_are_read(tmp_path):
    text = OPENCV_YAML.replace("dt: d", "dt: f") + ("extra: !!opencv-matrix\n   rows: 1\n"
                                                    "   cols: 2\n   dt: u\n   data: [1, 2]\n")
    cam = detect.load_camera(write(tmp_path, "calib.yaml", text))
    np.testing.assert_allclose(cam.K, K, rtol=1e-7)


@pytest.mark.parametrize("sep", ["\u2028", "\u2029", "\x0c", "\x1c", "\x85", "\x0b"])
def test_robot_and_yaml_lines_break_at_newlines_only(tmp_path, sep):
    # str.splitlines made two lines of one, and shifted the line numbers after it
    p = write(tmp_path, "robot.txt", f"a.png 0 0 0 0 0 0 1{sep}b.png 0 0 0 0 0 0 1\n"
                                     "c.png 0 0 0 0 0 0 1\n")
    bad = []
    lines = detect.read_robot(p, on_bad_line=lambda no, why: bad.append(no))
    assert [(r.name, r.line) for r in lines] == [("c.png", 2)] and bad == [1]
    assert parse_yaml(f"a: x{sep}b: 2\nc: 3\n") == {"a": f"x{sep}b: 2", "c": 3}


def test_robot_and_yaml_lines_break_at_crlf_and_cr(tmp_path):
    p = tmp_path / "robot.txt"
    p.write_bytes(b"# h\r\na.png 0 0 0 0 0 0 1\rb.png 0 0 0 0 0 0 1\r\nbad\n")
    bad = []
    lines = detect.read_robot(p, on_bad_line=lambda no, why: bad.append(no))
    assert [(r.name, r.line) for r in lines] == [("a.png", 2), ("b.png", 3)] and bad == [4]
    assert parse_yaml("a: 1\r\nb: 2\rc: 3\n") == {"a": 1, "b": 2, "c": 3}


@pytest.mark.parametrize("tok", ["3_25.5", "\u0663\u0662\u0665.\u0665", "\uff13\uff12\uff15",
                                 "1_0", "\u0663"])
def test_a_yaml_number_is_decimal_ascii(tmp_path, tok):
    assert parse_yaml(f"a: {tok}\n") == {"a": tok}  # text, not a number
    p = write(tmp_path, "info.yaml", ROS1_ECHO.replace("325.5", tok))
    with pytest.raises(detect.InputFileError, match=r"info.yaml: K holds"):
        detect.load_camera(p)


def test_yaml_numbers_in_every_decimal_form():
    assert parse_yaml("a: [1, -2, +3, 1.5, -.5, 5., 2.5e-3, 1E2]") == {
        "a": [1, -2, 3, 1.5, -0.5, 5.0, 2.5e-3, 100.0]}
    big = parse_yaml("a: 1" + "0" * 5000 + "\n")["a"]
    assert big == float("inf")  # beyond Python's int digits: refused later as not finite
