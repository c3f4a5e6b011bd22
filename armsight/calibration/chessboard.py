"""Chessboard views for intrinsic calibration, rendered through the exact camera model.

The simulated workcell has no chessboard (:func:`workcell_has_chessboard` asks its scenario options), so
the views are rendered here: for every output pixel, 4x4 sub-pixel samples are turned into rays with the
camera model (lens included), intersected with the board's plane, and shaded black or white by the square
they hit; the samples are averaged (anti-aliasing). This is a ray caster, not a warp of a flat picture.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from armsight.geometry.camera_model import CameraModel
from armsight.geometry.transforms import make_T, rot_x, rot_y, rot_z


@dataclasses.dataclass(frozen=True)
class Board:
    """A chessboard by its inner corners (``cols`` x ``rows``, OpenCV's pattern size) and square edge (m)."""

    cols: int = 9
    rows: int = 6
    square: float = 0.025
    margin_squares: float = 1.0  # white border around the squares

    @classmethod
    def parse(cls, text: str, square: float) -> Board:
        from armsight.errors import ConfigError

        try:
            c, r = (int(x) for x in text.lower().split("x"))
        except ValueError:
            raise ConfigError("expected COLSxROWS inner corners, e.g. 9x6", key="--board", value=text) from None
        if c < 2 or r < 2 or square <= 0:
            raise ConfigError("need at least 2x2 inner corners and a positive square size", key="--board",
                              value=(text, square))
        return cls(c, r, square)

    @property
    def pattern_size(self) -> tuple[int, int]:
        return self.cols, self.rows

    def object_points(self) -> np.ndarray:
        """(cols*rows, 3) inner corners in the board frame, row by row (OpenCV's order)."""
        j, i = np.mgrid[0:self.rows, 0:self.cols]
        return np.stack([i.ravel() * self.square, j.ravel() * self.square, np.zeros(i.size)], axis=1)

    @property
    def centre(self) -> np.ndarray:
        return np.array([(self.cols - 1) * self.square / 2, (self.rows - 1) * self.square / 2, 0.0])


def workcell_has_chessboard() -> bool:
    """Whether the simulator's scenarios can put a chessboard in the scene (a ``chessboard`` option)."""
    from armsight.sim.scenario import ScenarioConfig

    return "chessboard" in {f.name for f in dataclasses.fields(ScenarioConfig)}


def _shade(camera: CameraModel, uv: np.ndarray, T_cam_board: np.ndarray, board: Board,
           background: float) -> np.ndarray:
    """Grey level where each pixel position's ray meets the board (background when it misses)."""
    R, t = T_cam_board[:3, :3], T_cam_board[:3, 3]
    n = R[:, 2]  # the board's normal in the camera frame
    rays = camera.unproject(uv)
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = (t @ n) / (rays @ n)
    p = (rays * depth[:, None] - t) @ R  # board frame
    x, y, s = p[:, 0], p[:, 1], board.square
    m = board.margin_squares
    inside = (depth > 0) & (x >= -(1 + m) * s) & (x < (board.cols + m) * s) & \
        (y >= -(1 + m) * s) & (y < (board.rows + m) * s)
    squares = (x >= -s) & (x < board.cols * s) & (y >= -s) & (y < board.rows * s)
    black = squares & ((np.floor(x / s) + np.floor(y / s)) % 2 == 0)
    return np.where(inside, np.where(black, 20.0, 235.0), background)


def render_board(camera: CameraModel, T_cam_board: np.ndarray, board: Board, samples: int = 4,
                 background: int = 90) -> np.ndarray:
    """A grey image (uint8, height x width) of the board at ``T_cam_board``, seen through ``camera``.

    Each pixel is the mean of ``samples`` x ``samples`` rays spread over its area. Where the four corners
    of a pixel see the same shade the pixel is uniform and that shade is used without casting the rest.
    """
    h, w = camera.height, camera.width
    bg = float(background)
    v, u = np.mgrid[0:h + 1, 0:w + 1].astype(float) - 0.5  # pixel corners
    corner = _shade(camera, np.stack([u.ravel(), v.ravel()], axis=1), T_cam_board, board, bg).reshape(h + 1, w + 1)
    out = corner[:-1, :-1].copy()
    mixed = (corner[:-1, :-1] != corner[1:, :-1]) | (corner[:-1, :-1] != corner[:-1, 1:]) | \
        (corner[:-1, :-1] != corner[1:, 1:])
    rows, cols = np.nonzero(mixed)
    if len(rows):
        offs = (np.arange(samples) + 0.5) / samples - 0.5
        acc = np.zeros(len(rows))
        for dy in offs:
            for dx in offs:
                acc += _shade(camera, np.stack([cols + dx, rows + dy], axis=1), T_cam_board, board, bg)
        out[rows, cols] = acc / samples**2
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


def random_board_poses(camera: CameraModel, board: Board, n: int, seed: int = 0, distance: tuple[float, float]
                       = (0.25, 0.45), max_tilt_deg: float = 35.0, margin_px: float = 25.0) -> list[np.ndarray]:
    """``n`` varied T_cam_board with the whole board (and its margin) inside the image."""
    rng = np.random.default_rng(seed)
    s = board.square
    outline = np.array([[-s, -s, 0], [board.cols * s, -s, 0], [board.cols * s, board.rows * s, 0],
                        [-s, board.rows * s, 0]], dtype=float)
    poses: list[np.ndarray] = []
    while len(poses) < n:
        R = rot_z(rng.uniform(-np.pi, np.pi)) @ rot_x(np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg))) @ \
            rot_y(np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg)))
        d = rng.uniform(*distance)
        aim = np.array([rng.uniform(-0.25, 0.25), rng.uniform(-0.2, 0.2), 1.0])
        centre_cam = d * aim / np.linalg.norm(aim)
        T = make_T(R, centre_cam - R @ board.centre)
        corners_cam = outline @ R.T + T[:3, 3]
        if np.any(corners_cam[:, 2] <= 0.05):
            continue
        px = camera.project(corners_cam)
        if np.all(camera.in_image(px, margin=margin_px)):
            poses.append(T)
    return poses


def render_views(camera: CameraModel, board: Board, n: int = 15, seed: int = 0) -> list[np.ndarray]:
    return [render_board(camera, T, board) for T in random_board_poses(camera, board, n, seed)]
