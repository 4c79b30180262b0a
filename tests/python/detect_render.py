"""Synthetic target images for the axxb.detect tests: a board drawn into a 640x480 image
through the homography of a known pose, with blur and noise.

The board is drawn on a fine texture, warped into an image 4x the final size (linear
interpolation), and averaged down 4x4 (an area filter), so that edges are anti-aliased
as a camera's pixels integrate them. Pixel centres are at integer coordinates in every
image (OpenCV's convention), which fixes the sub-pixel offsets of the two resamplings.
numpy and cv2 only (no axxb), seeded generators.
"""
from __future__ import annotations

import math
from typing import Optional, Tuple

import cv2
import numpy as np

W, H = 640, 480
FX = FY = 600.0
CX, CY = 319.5, 239.5
K = np.array([[FX, 0.0, CX], [0.0, FY, CY], [0.0, 0.0, 1.0]])
SS = 4  # supersampling factor of the rendering

DARK, LIGHT = 40.0, 215.0


def rot(axis, angle_rad: float) -> np.ndarray:
    a = np.asarray(axis, dtype=float)
    return cv2.Rodrigues((a / np.linalg.norm(a) * angle_rad).reshape(3, 1))[0]


def rotation_angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


class Texture:
    """A board drawn at px_per_m texels a metre; (u0, v0) metres of the texel edge
    (0, 0) and the direction of the texture's rows (y_up: the metric y goes up)."""

    def __init__(self, img: np.ndarray, m_per_texel: float, x0: float, y0: float,
                 y_up: bool = False) -> None:
        self.img = img.astype(np.float32)
        self.m = m_per_texel
        self.x0, self.y0 = x0, y0
        self.y_up = y_up

    def texel_to_board(self) -> np.ndarray:
        """Texel-centre coordinates (integers at centres) -> board metres (x, y, 1)."""
        m = self.m
        if self.y_up:  # row 0 at the top is the largest y
            return np.array([[m, 0, self.x0 + 0.5 * m], [0, -m, self.y0 - 0.5 * m], [0, 0, 1]])
        return np.array([[m, 0, self.x0 + 0.5 * m], [0, m, self.y0 + 0.5 * m], [0, 0, 1]])


def chessboard_texture(cols: int, rows: int, square: float, texels: int = 96) -> Texture:
    """Inner corners cols x rows, the square between the first four corners dark (the
    frame of axxb's target schema), one square of white margin all round."""
    nx, ny = cols + 3, rows + 3  # outer squares and a square of margin on each side
    img = np.full((ny * texels, nx * texels), LIGHT, np.float32)
    for j in range(-1, rows):
        for i in range(-1, cols):
            if (i + j) % 2 == 0:
                y = (j + 2) * texels
                x = (i + 2) * texels
                img[y:y + texels, x:x + texels] = DARK
    m = square / texels
    return Texture(img, m, -2 * square, -2 * square)


def charuco_texture(board, texels: int = 96) -> Texture:
    """cv2.aruco.CharucoBoard's own drawing, with a square of margin; its frame has its
    origin at the board's top-left outer corner and y down the drawing."""
    cols, rows = board.getChessboardSize()
    sq = board.getSquareLength()
    img = board.generateImage(((cols + 2) * texels, (rows + 2) * texels), marginSize=texels,
                              borderBits=1)
    img = np.where(img > 127, LIGHT, DARK).astype(np.float32)
    return Texture(img, sq / texels, -sq, -sq)


def marker_texture(dictionary, marker_id: int, size: float, texels: int = 64) -> Texture:
    """One marker (cv2.aruco.generateImageMarker), size metres along its black edge,
    a white margin of half its size; the marker frame: origin at the centre, y up."""
    bits = dictionary.markerSize + 2
    side = bits * texels
    mk = cv2.aruco.generateImageMarker(dictionary, marker_id, side, borderBits=1)
    pad = side // 2
    img = np.full((side + 2 * pad, side + 2 * pad), LIGHT, np.float32)
    img[pad:pad + side, pad:pad + side] = np.where(mk > 127, LIGHT, DARK)
    m = size / side
    half = size / 2 + pad * m
    return Texture(img, m, -half, half, y_up=True)


def render(tex: Texture, T_camera_target: np.ndarray, *, blur_sigma: float = 0.8,
           noise_sigma: float = 2.0, rng: Optional[np.random.Generator] = None,
           background: float = 128.0, camera_matrix: Optional[np.ndarray] = None) -> np.ndarray:
    """The 8-bit grey W x H image of the texture at T_camera_target (pinhole
    camera_matrix, K by default, skew included; no distortion), blurred (Gaussian,
    pixels) and with Gaussian noise (grey levels)."""
    R, t = T_camera_target[:3, :3], T_camera_target[:3, 3]
    Kr = K if camera_matrix is None else np.asarray(camera_matrix, dtype=np.float64)
    H_board = Kr @ np.column_stack([R[:, 0], R[:, 1], t])  # board (x, y, 1) -> pixels
    H_lo = H_board @ tex.texel_to_board()
    # pixel centre u of the final image is u * SS + (SS - 1) / 2 of the fine one
    S = np.array([[SS, 0, (SS - 1) / 2.0], [0, SS, (SS - 1) / 2.0], [0, 0, 1]])
    fine = cv2.warpPerspective(tex.img, S @ H_lo, (W * SS, H * SS), flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_CONSTANT, borderValue=background)
    img = cv2.resize(fine, (W, H), interpolation=cv2.INTER_AREA).astype(np.float64)
    if blur_sigma > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_sigma)
    if noise_sigma > 0:
        g = rng if rng is not None else np.random.default_rng(0)
        img = img + g.normal(0.0, noise_sigma, img.shape)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def board_pose(rng: np.random.Generator, outline: np.ndarray, area_fraction: float = 1 / 3,
               max_tilt_deg: float = 40.0, min_tilt_deg: float = 10.0,
               tries: int = 200) -> np.ndarray:
    """A random T_camera_target at which the board (outline: its corners, N x 3 in the
    board frame, metres) covers area_fraction of the image and lies inside it with a
    margin: tilted by min..max_tilt_deg about a random in-plane axis, turned in its
    plane by up to 30 degrees, off-centre by a random shift."""
    centre = outline.mean(axis=0)
    for _ in range(tries):
        tilt = math.radians(rng.uniform(min_tilt_deg, max_tilt_deg))
        phi = rng.uniform(0, 2 * math.pi)
        spin = math.radians(rng.uniform(-30, 30))
        # the board faces the camera: its z (into the board) along the camera's z
        R = rot([math.cos(phi), math.sin(phi), 0], tilt) @ rot([0, 0, 1], spin)
        z = 0.5
        for _ in range(40):  # depth for the asked area (area ~ 1/z^2)
            T = np.eye(4)
            T[:3, :3] = R
            T[:3, 3] = np.array([0, 0, z]) - R @ centre
            a = _area(T, outline)
            if a <= 0:
                break
            z *= math.sqrt(a / (area_fraction * W * H))
        # a random shift within what keeps the board in view
        T[:3, 3] += np.array([rng.uniform(-0.25, 0.25) * z * W / FX * 0.5,
                              rng.uniform(-0.25, 0.25) * z * H / FY * 0.5, 0.0])
        p = _project(T, outline)
        if p is not None and (p[:, 0].min() > 15 and p[:, 0].max() < W - 16
                              and p[:, 1].min() > 15 and p[:, 1].max() < H - 16):
            return T
    raise RuntimeError("no pose keeps the board in view")


def _project(T: np.ndarray, pts: np.ndarray) -> Optional[np.ndarray]:
    c = (T[:3, :3] @ pts.T).T + T[:3, 3]
    if (c[:, 2] <= 0).any():
        return None
    p = (K @ c.T).T
    return p[:, :2] / p[:, 2:3]


def _area(T: np.ndarray, outline: np.ndarray) -> float:
    p = _project(T, outline)
    if p is None:
        return -1.0
    return float(abs(cv2.contourArea(p.astype(np.float32))))


def outline_of(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]])


def pose_error(T_true: np.ndarray, T_est: np.ndarray) -> Tuple[float, float]:
    """(rotation error in degrees, translation error in mm)."""
    return (rotation_angle_deg(T_true[:3, :3], T_est[:3, :3]),
            1000.0 * float(np.linalg.norm(T_true[:3, 3] - T_est[:3, 3])))
