"""Intrinsic calibration on rendered chessboard views recovers the simulated camera's K within 1%.

The simulator has no chessboard (workcell_has_chessboard), so the views are ray-cast through the sim
camera's exact pinhole model with 4x4 anti-aliasing (armsight.calibration.chessboard).
"""

import numpy as np
import pytest

from armsight.calibration.chessboard import Board, render_views, workcell_has_chessboard
from armsight.calibration.intrinsics import calibrate_intrinsics
from armsight.config.camera_info_file import load_camera_info
from armsight.geometry.camera_model import CameraModel

USB_K = np.array([[521.889, 0.0, 339.687], [0.0, 525.090, 240.343], [0.0, 0.0, 1.0]])
USB_D = np.array([-0.471447, 0.179323, 0.005322, -0.008937, 0.0])


def sim_camera() -> CameraModel:
    from armsight.sim import model as sim_model  # the simulator's own numbers, not a copy

    info = load_camera_info()
    assert (info.fx, info.fy, info.cx, info.cy) == (sim_model.FX, sim_model.FY, sim_model.CX, sim_model.CY)
    return CameraModel.from_camera_info(info)


def test_the_workcell_has_no_chessboard_so_views_are_ray_cast():
    assert workcell_has_chessboard() is False


def test_recovers_the_sim_K_within_one_percent():
    cam = sim_camera()
    board = Board(9, 6, 0.025)
    views = render_views(cam, board, n=10, seed=3)
    res = calibrate_intrinsics([(f"v{i}", v) for i, v in enumerate(views)], board)
    assert len(res.used) == 10 and res.rms_px < 0.3
    K = res.camera.K
    for got, want in ((K[0, 0], cam.fx), (K[1, 1], cam.fy), (K[0, 2], cam.cx), (K[1, 2], cam.cy)):
        assert got == pytest.approx(want, rel=0.01)
    assert np.abs(res.camera.D).max() < 0.1  # a pinhole camera: next to no distortion


def test_recovers_a_usb_lens_too():
    cam = CameraModel(USB_K, USB_D, 640, 480)
    board = Board(9, 6, 0.025)
    views = render_views(cam, board, n=10, seed=5)
    res = calibrate_intrinsics([(f"v{i}", v) for i, v in enumerate(views)], board)
    assert res.camera.K[0, 0] == pytest.approx(USB_K[0, 0], rel=0.01)
    assert res.camera.K[1, 1] == pytest.approx(USB_K[1, 1], rel=0.01)
    assert res.camera.D[0] == pytest.approx(USB_D[0], abs=0.03)
    # what matters: undistortion agrees with the true lens to a fraction of a pixel
    uv = np.array([[150.0, 120.0], [500.0, 380.0], [320.0, 240.0], [160.0, 360.0]])  # where the views saw the board
    assert np.abs(res.camera.undistort_points(uv) - cam.undistort_points(uv)).max() < 0.5


def test_too_few_views_is_an_error():
    from armsight.errors import ConfigError

    blank = np.full((480, 640), 128, np.uint8)
    with pytest.raises(ConfigError, match="need at least 3"):
        calibrate_intrinsics([("a", blank), ("b", blank)], Board())
