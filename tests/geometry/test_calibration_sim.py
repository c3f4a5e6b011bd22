"""The calibration tools in the simulated workcell, against its ground truth."""

import json

import numpy as np
import pytest

from armsight.calibration.extrinsics import nominal_T_world_tag, nominal_transform, run_extrinsics
from armsight.calibration.hand_eye import run_hand_eye
from armsight.calibration.offsets import fit_axis_correction, match_nearest
from armsight.config.transform_file import read_transform, write_transform
from armsight.geometry.camera_model import CameraModel
from armsight.geometry.table_mapping import TableMapping, VendorTableMapping, world_to_pixel
from armsight.geometry.transforms import invert_T, rotation_angle_deg
from armsight.robot.kinematics import camera_pose_pulses
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")


@pytest.fixture(scope="module")
def tag_world():
    from armsight.bringup.world import WorldOptions, open_world
    from armsight.sim.scenario import ScenarioConfig

    w = open_world(WorldOptions(robot="sim", scenario=ScenarioConfig(blocks=0, calibration_tag=True,
                                                                     overview_camera=False), profile=JETARM))
    yield w
    w.close()


def test_extrinsics_find_the_tag_where_it_is(tag_world, tmp_path):
    from armsight.calibration.extrinsics import sim_tag_height

    h = sim_tag_height(tag_world)
    assert 0.0 <= h < 0.002  # a decal on the sheet
    res = run_extrinsics(tag_world, T_world_tag=nominal_T_world_tag(h))
    T_true = invert_T(tag_world.sim.T_world_cam()) @ nominal_T_world_tag(h)
    assert np.linalg.norm(res.T_cam_tag[:3, 3] - T_true[:3, 3]) < 0.002
    assert rotation_angle_deg(res.T_cam_tag[:3, :3], T_true[:3, :3]) < 2.0  # one 5 cm tag: about a degree
    assert res.reprojection_px < 0.5
    # white_area_pose_world through forward kinematics lands on the work-area centre
    assert res.transform.white_area_pose_world[:3, 3] == pytest.approx([0.1655, 0.009, h], abs=0.001)
    # the file is the vendor's format, reads back the same, and is close to the shipped default
    p = write_transform(tmp_path / "transform.yaml", res.transform)
    back = read_transform(p)
    assert np.allclose(back.extristric, res.transform.extristric)
    assert np.abs(back.extristric - nominal_transform(profile=JETARM).extristric).max() < 0.03
    # mapping true top-face points through the calibrated file: sub-millimetre over the work area
    cam = tag_world.camera_info
    xs, ys = np.meshgrid(np.linspace(0.11, 0.22, 6), np.linspace(-0.065, 0.083, 6))
    P = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, 0.03)], axis=1)
    uv = world_to_pixel(P, cam, tag_world.sim.T_world_cam())
    for m in (TableMapping.from_transform(cam, back), VendorTableMapping(cam, back)):
        err = np.linalg.norm((m.pixel_to_world(uv, 0.03) - P)[:, :2], axis=1)
        assert err.max() < 0.0015


def test_hand_eye_recovers_the_camera_mount(tag_world):
    res, used = run_hand_eye(tag_world, frames=2)
    T_true = invert_T(tag_world.sim.T_world_tool()) @ tag_world.sim.T_world_cam()
    assert res.poses >= 6 and len(used) == res.poses
    assert np.linalg.norm(res.T_tool_cam[:3, 3] - T_true[:3, 3]) < 0.002
    assert rotation_angle_deg(res.T_tool_cam[:3, :3], T_true[:3, :3]) < 0.5
    assert res.reprojection_px < 0.5 and res.position_spread_mm < 1.0


def test_offset_fit_recovers_scale_and_offset():
    rng = np.random.default_rng(0)
    true = np.column_stack([rng.uniform(0.11, 0.22, 20), rng.uniform(-0.07, 0.09, 20), np.full(20, 0.03)])
    scale, offset = np.array([1.0, 0.97, 1.0]), np.array([0.009, -0.006, 0.0])
    measured = (true - offset) / scale + rng.normal(0, 0.0002, true.shape) * [1, 1, 0]
    fit = fit_axis_correction(measured, true)
    assert fit.correction.scale[:2] == pytest.approx([1.0, 0.97], abs=0.01)
    assert fit.correction.offset[:2] == pytest.approx([0.009, -0.006], abs=0.002)
    assert fit.rms_after_mm < 0.5 < fit.rms_before_mm
    # matching: nearest first, one to one, within the gate
    pairs = match_nearest(true[[3, 1, 7]] + 0.001, true, gate=0.02)
    assert sorted(pairs) == [(0, 3), (1, 1), (2, 7)]
    assert match_nearest(np.array([[0.5, 0.5, 0.03]]), true, gate=0.02) == []  # nothing near


def test_pixel_to_world_cli(capsys):
    from armsight.cli.main import main

    assert main(["geometry", "pixel-to-world", "--pixel", "300,320", "--height", "0.03", "--pulses",
                 "500,520,210,50,500", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    cam = CameraModel.pinhole(450, 450, 320, 240, 640, 480)
    want = TableMapping(cam, camera_pose_pulses([500, 520, 210, 50, 500], JETARM)).pixel_to_world([300, 320], 0.03)
    assert out["world"] == pytest.approx(want.tolist(), abs=1e-6)
    assert main(["geometry", "pixel-to-world", "--pixel", "300,320", "--height", "0.03", "--transform",
                 str(read_transform().source), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["world"] == pytest.approx(want.tolist(), abs=1e-5)
    assert main(["geometry", "pixel-to-world", "--pixel", "300", "--pulses", "500,520,210,50,500"]) == 2
    assert "--pixel" in capsys.readouterr().err


def test_localization_eval_small():
    from armsight.eval.localization import evaluate

    res = evaluate(seeds=2, blocks=5, profile=JETARM)
    assert res["blocks"] >= 8 and res["missed"] <= 1
    assert res["median_err_mm"] <= 1.5 and res["p95_err_mm"] <= 3.0
    assert res["naive_median_err_mm"] > 3.0  # the height correction is what matters
