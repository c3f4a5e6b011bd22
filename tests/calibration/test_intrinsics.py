"""Intrinsics from chessboard views: a view that disagrees with the others is left out."""

from __future__ import annotations

import pytest

from armsight.calibration.chessboard import Board, render_sim_views
from armsight.calibration.intrinsics import calibrate_intrinsics, intrinsics_error
from armsight.robot.profile_registry import get_profile


def test_a_realistic_camera_comes_back_and_shadowed_views_are_left_out():
    # Seed 3's moving shadow crosses the board in several views: kept, they pull the principal point ~6 px.
    views, truth = render_sim_views(Board(), 20, 3, profile=get_profile("jetarm"), realism="realistic")
    res = calibrate_intrinsics([(n, img) for n, img, _ in views], Board(), fix_k3=True)
    err = intrinsics_error(res.camera, truth)
    assert res.rejected and len(res.used) + len(res.rejected) == 20
    assert abs(err["cx_err_px"]) < 1.5 and abs(err["cy_err_px"]) < 1.5
    assert abs(err["fx_err_pct"]) < 0.5 and err["ray_err_px_median"] < 1.5
    assert truth.fx != pytest.approx(450.0)  # the drawn camera, not the shipped one
    everything = calibrate_intrinsics([(n, img) for n, img, _ in views], Board(), fix_k3=True, reject_outliers=False)
    assert not everything.rejected and everything.rms_px > 2 * res.rms_px
    assert abs(intrinsics_error(everything.camera, truth)["cx_err_px"]) > 2 * abs(err["cx_err_px"])
