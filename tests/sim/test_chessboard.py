"""The chessboard plate: posed anywhere (full orientation), rendered with its corners where they project."""

import cv2
import numpy as np
import pytest

from armsight.calibration.chessboard import BOARD_VIEW_PULSES, Board
from armsight.calibration.intrinsics import find_corners
from armsight.errors import ConfigError
from armsight.geometry.transforms import make_T, rot_x, rot_y, rot_z
from armsight.robot.profile_registry import get_profile
from armsight.sim.scenario import ScenarioConfig
from armsight.sim.workcell import Workcell

JETARM = get_profile("jetarm")


def _projected_corners(cell: Workcell, board: Board) -> np.ndarray:
    T = np.linalg.inv(cell.T_world_cam()) @ cell.T_world_board()
    p = board.object_points() @ T[:3, :3].T + T[:3, 3]
    uv = p @ cell.K.T
    return uv[:, :2] / uv[:, 2:]


@pytest.mark.parametrize("pattern,square", [((9, 6), 0.025), ((7, 5), 0.03)])
def test_rendered_corners_sit_where_the_board_pose_projects_them(pattern, square):
    board = Board(*pattern, square)
    cell = Workcell(ScenarioConfig(blocks=0, overview_camera=False, chessboard=True, chessboard_pattern=pattern,
                                   chessboard_square=square), profile=JETARM)
    try:
        cell.set_pose(BOARD_VIEW_PULSES)
        for tilt_x, tilt_y, turn, dist in [(0, 0, 0, 0.3), (30, -20, 40, 0.32), (-25, 30, 100, 0.34)]:
            R = rot_z(np.radians(turn)) @ rot_x(np.radians(tilt_x)) @ rot_y(np.radians(tilt_y))
            T_cam_board = make_T(R, np.array([0.0, 0.0, dist]) - R @ board.centre)
            cell.set_board_pose(cell.T_world_cam() @ T_cam_board)
            np.testing.assert_allclose(np.linalg.inv(cell.T_world_cam()) @ cell.T_world_board(), T_cam_board,
                                       atol=1e-9)
            found = find_corners(cv2.cvtColor(cell.render_wrist(), cv2.COLOR_BGR2GRAY), board)
            assert found is not None
            want = _projected_corners(cell, board)
            # a 180-degree turn of a board maps its corners onto themselves in reverse order
            err = min(np.abs(found - want).max(), np.abs(found[::-1] - want).max())
            assert err < 0.2  # pixels: sharp texture, corners where the geometry puts them
    finally:
        cell.close()


def test_no_board_unless_asked_and_poses_must_be_rigid():
    cell = Workcell(ScenarioConfig(blocks=0, overview_camera=False), profile=JETARM)
    try:
        with pytest.raises(ConfigError, match="no chessboard"):
            cell.set_board_pose(np.eye(4))
    finally:
        cell.close()
    cell = Workcell(ScenarioConfig(blocks=0, overview_camera=False, chessboard=True), profile=JETARM)
    try:
        with pytest.raises(ConfigError, match="rigid"):
            cell.set_board_pose(np.diag([1.0, 1.0, -1.0, 1.0]))
    finally:
        cell.close()
    with pytest.raises(ConfigError, match="chessboard"):
        ScenarioConfig(chessboard=True, chessboard_pattern=(1, 6)).validate()
