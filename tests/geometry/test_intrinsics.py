"""Intrinsic calibration on chessboard views rendered by the simulator recovers the simulated camera's K.

The views are MuJoCo renders of the workcell's chessboard plate (ScenarioConfig(chessboard=True)) taken
by its wrist camera, so the test checks the simulator's camera as well as the calibration code.
"""

import numpy as np
import pytest

from armsight.calibration.chessboard import Board, render_sim_views, workcell_has_chessboard
from armsight.calibration.intrinsics import calibrate_intrinsics
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")


def _calibrate(n: int, seed: int, lens_distortion: bool = False):
    board = Board(9, 6, 0.025)
    views, truth = render_sim_views(board, n, seed=seed, lens_distortion=lens_distortion, profile=JETARM)
    res = calibrate_intrinsics([(name, img) for name, img, _ in views], board)
    return res, truth


def test_recovers_the_sim_K_within_one_percent():
    from armsight.sim import model as sim_model

    assert workcell_has_chessboard()
    res, truth = _calibrate(11, seed=3)
    # the simulator's camera model is its model's numbers, not a copy
    assert (truth.fx, truth.fy, truth.cx, truth.cy) == (sim_model.FX, sim_model.FY, sim_model.CX, sim_model.CY)
    assert len(res.used) == 11 and res.rms_px < 0.2
    K = res.camera.K
    for got, want in ((K[0, 0], truth.fx), (K[1, 1], truth.fy), (K[0, 2], truth.cx), (K[1, 2], truth.cy)):
        assert got == pytest.approx(want, rel=0.01)
    assert np.abs(res.camera.D).max() < 0.05  # a pinhole camera: next to no distortion


def test_recovers_the_simulated_usb_lens_too():
    res, truth = _calibrate(11, seed=5, lens_distortion=True)
    assert res.camera.K[0, 0] == pytest.approx(truth.fx, rel=0.01)
    assert res.camera.K[1, 1] == pytest.approx(truth.fy, rel=0.01)
    assert res.camera.D[0] == pytest.approx(truth.D[0], abs=0.03)
    # what matters: undistortion agrees with the true lens to a fraction of a pixel where the views saw the board
    uv = np.array([[150.0, 120.0], [500.0, 380.0], [320.0, 240.0], [160.0, 360.0]])
    assert np.abs(res.camera.undistort_points(uv) - truth.undistort_points(uv)).max() < 0.5


def test_too_few_views_is_an_error():
    from armsight.errors import ConfigError

    blank = np.full((480, 640), 128, np.uint8)
    with pytest.raises(ConfigError, match="need at least 3"):
        calibrate_intrinsics([("a", blank), ("b", blank)], Board())
