"""Chessboard views for intrinsic calibration: the board, and views of it rendered by the simulator.

The simulated workcell can hold a chessboard plate (``ScenarioConfig(chessboard=True)``) on a mocap body.
:func:`render_workcell_views` turns the wrist camera to look level along world +x (the arm held up, as a
person would hold a board in front of the real camera; at the observation pose the board would sink into
the table) and poses the board in front of it at varied distances and tilts, the whole board in view.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from armsight.geometry.camera_model import CameraModel
from armsight.geometry.transforms import make_T, rot_x, rot_y, rot_z
from armsight.robot.profile import RobotProfile

# The wrist camera at 0.41 m above the table, looking level along world +x: nothing but the far wall behind
# a board 0.2-0.4 m in front of it.
BOARD_VIEW_PULSES = (500, 500, 500, 125, 500)


@dataclasses.dataclass(frozen=True)
class Board:
    """A chessboard by its inner corners (``cols`` x ``rows``, OpenCV's pattern size) and square edge (m)."""

    cols: int = 9
    rows: int = 6
    square: float = 0.025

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


def random_board_poses(camera: CameraModel, board: Board, n: int, seed: int = 0,
                       distance: tuple[float, float] = (0.2, 0.35), max_tilt_deg: float = 35.0,
                       border_squares: float = 0.5, margin_px: float = 6.0) -> list[np.ndarray]:
    """``n`` varied T_cam_board (board centre ``distance`` along a ray near the optical axis, tilted up to
    ``max_tilt_deg`` about its x and y axes, any turn about its normal) with the squares and
    ``border_squares`` of their white margin inside the image, ``margin_px`` clear of its edges.

    Near the short end of ``distance`` only the views facing the camera fit (a 9x6 board of 25 mm squares
    and half a square of margin is 0.275 m wide; the simulated camera sees 0.284 m at 0.2 m).
    """
    rng = np.random.default_rng(seed)
    s, b = board.square, board.square * border_squares
    x0, x1, y0, y1 = -s - b, board.cols * s + b, -s - b, board.rows * s + b
    edge = np.linspace(0.0, 1.0, 9)[:, None]  # points along each edge: a distorted edge bows outward
    outline = np.concatenate([[[x0, y0]] + edge * [x1 - x0, 0], [[x1, y0]] + edge * [0, y1 - y0],
                              [[x1, y1]] - edge * [x1 - x0, 0], [[x0, y1]] - edge * [0, y1 - y0]])
    outline = np.column_stack([outline, np.zeros(len(outline))])
    poses: list[np.ndarray] = []
    for _ in range(10000 * n):
        if len(poses) == n:
            break
        R = rot_z(rng.uniform(-np.pi, np.pi)) @ rot_x(np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg))) @ \
            rot_y(np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg)))
        aim = np.array([rng.uniform(-0.15, 0.15), rng.uniform(-0.12, 0.12), 1.0])
        centre_cam = rng.uniform(*distance) * aim / np.linalg.norm(aim)
        T = make_T(R, centre_cam - R @ board.centre)
        corners_cam = outline @ R.T + T[:3, 3]
        if np.all(corners_cam[:, 2] > 0.05) and np.all(camera.in_image(camera.project(corners_cam), margin=margin_px)):
            poses.append(T)
    if len(poses) < n:
        from armsight.errors import ConfigError

        raise ConfigError("the board does not fit the image at these distances", key="distance", value=distance)
    return poses


def render_workcell_views(cell, board: Board, n: int, seed: int = 0) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """``n`` wrist-camera renders (name, BGR image, true T_cam_board) of the workcell's chessboard.

    ``cell`` is a :class:`armsight.sim.workcell.Workcell` whose scenario has ``chessboard=True`` with this
    board's pattern and square. The arm goes to :data:`BOARD_VIEW_PULSES`; each view poses the board at
    ``T_world_cam @ T_cam_board`` with poses from :func:`random_board_poses` (through the sim's lens).
    """
    from armsight.errors import ConfigError

    sc = cell.scenario
    if not sc.chessboard or tuple(sc.chessboard_pattern) != board.pattern_size or \
            not np.isclose(sc.chessboard_square, board.square):
        raise ConfigError(f"the workcell's chessboard is not the {board.cols}x{board.rows} board of "
                          f"{board.square} m squares", key="chessboard",
                          value=(sc.chessboard, sc.chessboard_pattern, sc.chessboard_square))
    cell.set_pose(BOARD_VIEW_PULSES)
    T_world_cam = cell.T_world_cam()
    views = []
    for i, T_cam_board in enumerate(random_board_poses(cell.camera_info, board, n,
                                                       seed)):
        cell.set_board_pose(T_world_cam @ T_cam_board)
        views.append((f"sim_view_{i:03d}", cell.render_wrist().copy(), T_cam_board))
    return views


def render_sim_views(board: Board, n: int, seed: int = 0, lens_distortion: bool = False, *, profile: RobotProfile,
                     realism: str = "nominal") -> tuple[list[tuple[str, np.ndarray, np.ndarray]], CameraModel]:
    """Open a workcell holding ``board`` (no blocks), render ``n`` views, close it; also the sim's true camera
    (at ``realism``, the camera of ``seed``'s arm: its own intrinsics and lens)."""
    from armsight.bringup.sim_world import open_workcell
    from armsight.sim.scenario import ScenarioConfig

    scenario = ScenarioConfig(seed=seed, blocks=0, overview_camera=False, lens_distortion=lens_distortion,
                              chessboard=True, chessboard_pattern=board.pattern_size, chessboard_square=board.square,
                              realism=realism)
    with open_workcell(scenario, profile) as cell:
        views = render_workcell_views(cell, board, n, seed)
        gt, info = cell.ground_truth(), cell.camera_info
        D = gt.D if gt.D is not None else info.D
        return views, CameraModel(K=np.asarray(gt.K, float), D=np.asarray(D, float), width=info.width,
                                  height=info.height)
