import cv2
import numpy as np
import pytest

from armsight.calibration.extrinsics import DEFAULT_TAG_SIZE, nominal_T_world_tag
from armsight.calibration.servos import (
    TagView,
    project_views,
    roll_into_servo5,
    servo_poses,
    solve_servo_offsets,
    tag_corners_world,
)
from armsight.config.camera_info_file import load_camera_info
from armsight.errors import ArmsightError
from armsight.geometry.transforms import make_T
from armsight.robot.collision import collision_reason
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")
CAMERA = load_camera_info()
T_WORLD_TAG = nominal_T_world_tag(0.0006)


def _views(offsets, T_tool_cam, poses, rng, noise_px=0.1):
    pulses = np.array(poses, dtype=float)
    px = project_views(offsets, T_tool_cam, pulses, tag_corners_world(T_WORLD_TAG, DEFAULT_TAG_SIZE), CAMERA, JETARM)
    px = px + rng.normal(0.0, noise_px, px.shape)
    return [TagView(p, c) for p, c in zip(pulses, px, strict=True)]


def test_the_poses_see_the_tag_and_clear_everything():
    poses = servo_poses(JETARM, CAMERA)
    assert len(poses) == 30 and poses[0] == tuple(JETARM.poses.observation)
    assert poses == servo_poses(JETARM, CAMERA)  # the same list every time
    assert all(collision_reason(JETARM.angles_deg(p), JETARM) is None for p in poses)
    spread = np.ptp(np.array(poses), axis=0)
    assert np.all(spread[:4] > 100)  # far apart: what separates the offsets from the mount


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_offsets_of_servos_1_to_4_come_back_with_a_shifted_mount(seed):
    rng = np.random.default_rng(seed)
    true = rng.integers(-12, 13, size=5).astype(float)
    R, _ = cv2.Rodrigues(np.radians(rng.uniform(-2.0, 2.0, 3)).reshape(3, 1))
    mount = np.asarray(JETARM.T_tool_cam) @ make_T(R, rng.uniform(-0.003, 0.003, 3))
    fit = solve_servo_offsets(_views(true, mount, servo_poses(JETARM, CAMERA), rng), CAMERA, JETARM, T_WORLD_TAG)
    got = np.array([fit.offsets[s] for s in (1, 2, 3, 4)])
    assert np.abs(got - true[:4]).max() < 0.5
    assert fit.offsets[5] == 0.0 and fit.unobservable == [5]
    assert fit.residual_px < 0.3 < fit.residual_before_px
    assert fit.deviations == {s: -int(round(fit.offsets[s])) for s in (1, 2, 3, 4, 5)}


def test_the_roll_offset_goes_into_the_mount():
    # Servo 5's offset and a mount rolled about the tool's x axis look the same from the camera: the fit
    # explains the views (small residual) with the roll in the mount and servos 1..4 at zero.
    rng = np.random.default_rng(5)
    true = np.array([0.0, 0.0, 0.0, 0.0, 10.0])
    fit = solve_servo_offsets(_views(true, np.asarray(JETARM.T_tool_cam), servo_poses(JETARM, CAMERA), rng),
                              CAMERA, JETARM, T_WORLD_TAG)
    assert np.abs([fit.offsets[s] for s in (1, 2, 3, 4)]).max() < 0.3 and fit.residual_px < 0.3
    R = np.asarray(JETARM.T_tool_cam)[:3, :3].T @ fit.T_tool_cam[:3, :3]
    assert np.degrees(np.arccos((np.trace(R) - 1) / 2)) == pytest.approx(10 * 0.24, abs=0.1)
    # On the prior that the mount is square, the roll is servo 5's: its offset back, the mount the profile's.
    moved = roll_into_servo5(fit, JETARM)
    assert moved.offsets[5] == pytest.approx(10.0, abs=0.3) and moved.roll_in_servo5
    np.testing.assert_allclose(moved.T_tool_cam, JETARM.T_tool_cam, atol=2e-4)
    views = _views(true, np.asarray(JETARM.T_tool_cam), servo_poses(JETARM, CAMERA)[:3], np.random.default_rng(1), 0.0)
    o = np.array([moved.offsets[s] for s in (1, 2, 3, 4, 5)])
    same = project_views(o, moved.T_tool_cam, np.array([v.pulses for v in views]),
                         tag_corners_world(T_WORLD_TAG, DEFAULT_TAG_SIZE), CAMERA, JETARM)
    np.testing.assert_allclose(same, np.array([v.corners for v in views]), atol=0.3)  # the camera as fitted


def test_too_few_views_is_an_error():
    with pytest.raises(ArmsightError, match="at least 6"):
        solve_servo_offsets([TagView(np.zeros(5), np.zeros((4, 2)))] * 3, CAMERA, JETARM, T_WORLD_TAG)


def test_calibrate_servos_writes_the_file_the_run_applies(tmp_path, capsys):
    import json

    from armsight.bringup.world import WorldOptions, open_world
    from armsight.cli.main import main
    from armsight.config.servo_offsets_file import read_servo_offsets
    from armsight.robot.servo_bus import DeviatedServoBus

    out = tmp_path / "servo_offsets.yaml"
    assert main(["calibrate", "servos", "--json", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    # The nominal simulator has no offsets: the fit finds (nearly) none, and the corners fit to a fraction of a pixel.
    assert summary["views"] == 30 and summary["residual_px"] < 0.3
    assert summary["sim_truth"]["median_abs_error_pulses"] < 1.0
    assert read_servo_offsets(out) == {int(k): v for k, v in summary["deviation"].items()}
    world = open_world(WorldOptions(profile=JETARM, servo_offsets=out))
    try:
        assert isinstance(world.bus, DeviatedServoBus) and world.bus.deviation == read_servo_offsets(out)
    finally:
        world.close()


def test_calibrated_kinematics_from_the_servo_file(tmp_path):
    """What calibrate servos' file says beyond the deviations: the fitted links in the chain, and the part of
    each offset the whole-pulse deviation leaves (a read-back still misses it)."""
    from armsight.calibration.servos import calibrated_kinematics
    from armsight.config.servo_offsets_file import write_servo_offsets

    path = write_servo_offsets(tmp_path / "servo_offsets.yaml", {1: 2, 2: -9, 3: 0, 4: -13, 5: 15}, extra={
        "estimate": {1: -1.648, 2: 9.046, 3: 0.2, 4: 13.138, 5: -14.975},
        "link_deltas_m": {"base_height": 0.0002, "link2": -0.0005}})
    kin = calibrated_kinematics(path, JETARM)
    assert np.allclose(kin.residual_offsets, [0.352, 0.046, 0.2, 0.138, 0.025])
    assert kin.profile.links.base_height == pytest.approx(JETARM.links.base_height + 0.0002)
    assert kin.profile.links.link2 == pytest.approx(JETARM.links.link2 - 0.0005)
    assert kin.profile.links.link1 == JETARM.links.link1
    obs = np.array(JETARM.poses.observation, dtype=float)
    assert np.allclose(kin.expected_pulses(obs), obs + kin.residual_offsets)
    # A file with deviations only (an older one): the profile as it is, nothing left over.
    bare = calibrated_kinematics(write_servo_offsets(tmp_path / "bare.yaml", {1: 3}), JETARM)
    assert bare.profile is JETARM and not bare.residual_offsets.any()
