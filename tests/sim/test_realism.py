"""The realism levels' error model: each error source moves the simulated robot or image as specified."""

from __future__ import annotations

import numpy as np
import pytest

from armsight.robot.kinematics import camera_pose, fk_T_world_tool
from armsight.robot.profile_registry import get_profile
from armsight.sim.realism import LEVEL_RANGES, CameraErrors, ErrorModel, Errors, RobotErrors, SceneLook
from armsight.sim.scenario import ScenarioConfig
from armsight.sim.workcell import Workcell

JETARM = get_profile("jetarm")
OBS = list(JETARM.poses.observation)


def _cell(errors: Errors, **kw) -> Workcell:
    return Workcell(ScenarioConfig(seed=kw.pop("seed", 3), blocks=kw.pop("blocks", 3), overview_camera=False,
                                   **kw), JETARM, errors)


def test_nominal_draw_is_exact_and_levels_are_seeded():
    e = ErrorModel.draw("nominal", 5)
    assert e.nominal and e.robot.is_exact and e.camera == CameraErrors() and e.look == SceneLook()
    a, b = ErrorModel.draw("realistic", 5), ErrorModel.draw("realistic", 5)
    assert a.robot.servo_offsets == b.robot.servo_offsets and a.look == b.look
    assert ErrorModel.draw("realistic", 6).robot.servo_offsets != a.robot.servo_offsets


@pytest.mark.parametrize("level", ["realistic", "harsh"])
def test_drawn_errors_stay_in_their_ranges(level):
    r = LEVEL_RANGES[level]
    for seed in range(20):
        e = ErrorModel.draw(level, seed)
        assert all(abs(v) <= r.servo_offset_pulses for v in e.robot.servo_offsets.values())
        assert all(abs(v) <= r.link_m for v in e.robot.link_deltas.values())
        assert np.linalg.norm(e.robot.T_mount_error[:3, 3]) <= r.mount_m + 1e-12
        angle = np.degrees(np.arccos(np.clip((np.trace(e.robot.T_mount_error[:3, :3]) - 1) / 2, -1, 1)))
        assert angle <= r.mount_deg + 1e-9
        assert abs(e.camera.focal_scale[0] - 1) <= r.focal_frac
        assert all(abs(v) <= r.principal_px for v in e.camera.principal_shift_px)
        assert r.light_intensity[0] <= e.look.light_intensity <= r.light_intensity[1]
        assert r.colour_temp_k[0] <= e.look.colour_temp_k <= r.colour_temp_k[1]


def test_a_servo_offset_moves_the_joint_and_reads_back_as_commanded():
    k = 10
    cell = _cell(Errors(level="realistic", robot=RobotErrors(servo_offsets={2: k})), blocks=0)
    try:
        cell.set_pose(OBS)
        angles = cell.joint_angles_deg()
        nominal = JETARM.angles_deg(OBS)
        deg = JETARM.joint(2).deg_per_pulse
        assert angles[1] - nominal[1] == pytest.approx(JETARM.joint(2).sign * deg * k, abs=0.05)
        assert abs(deg * k) == pytest.approx(0.24 * k, rel=0.01)
        np.testing.assert_allclose(np.delete(angles, 1), np.delete(nominal, 1), atol=0.05)
        assert cell.bus.read_positions(JETARM.arm_servo_ids) == dict(zip(JETARM.arm_servo_ids, OBS, strict=True))
    finally:
        cell.close()


def test_deadband_and_read_noise_stay_within_their_pulses():
    cell = _cell(Errors(level="realistic", robot=RobotErrors(deadband_pulses=1, read_noise_pulses=0.5)), blocks=0)
    try:
        target = [p + 30 for p in OBS]
        cell.bus.move(0.5, list(zip(JETARM.arm_servo_ids, target, strict=True)))
        cell.advance(1.5)
        err = cell.joint_angles_deg() - JETARM.angles_deg(target)
        deg = np.array([j.deg_per_pulse for j in JETARM.joints])
        assert np.all(np.abs(err) <= 1.05 * deg + 0.05) and np.any(np.abs(err) > 0.01)
        reads = cell.bus.read_positions(JETARM.arm_servo_ids)
        assert all(abs(reads[s] - t) <= 3 for s, t in zip(JETARM.arm_servo_ids, target, strict=True))
    finally:
        cell.close()


def test_a_link_length_error_moves_the_tool_site_by_that_much():
    d = 0.001
    cell = _cell(Errors(level="realistic", robot=RobotErrors(link_deltas={"link3": d})), blocks=0)
    try:
        cell.set_pose(OBS)
        T = cell.T_world_tool()
        angles = JETARM.angles_deg(OBS)
        nominal = fk_T_world_tool(angles, JETARM)
        # The tool point moves along its approach axis by the extra length; the apps' FK does not know.
        np.testing.assert_allclose(T[:3, 3] - nominal[:3, 3], d * nominal[:3, 0], atol=2e-5)
        true = RobotErrors(link_deltas={"link3": d}).true_profile(JETARM)
        np.testing.assert_allclose(T[:3, 3], fk_T_world_tool(angles, true)[:3, 3], atol=2e-5)
    finally:
        cell.close()


def test_a_camera_mount_error_moves_the_true_camera():
    E = np.eye(4)
    E[:3, 3] = (0.003, 0.0, 0.0)
    cell = _cell(Errors(level="realistic", robot=RobotErrors(T_mount_error=E)), blocks=0)
    try:
        cell.set_pose(OBS)
        nominal = camera_pose(JETARM.angles_deg(OBS), JETARM)
        np.testing.assert_allclose(cell.T_world_cam(), nominal @ E, atol=2e-5)
    finally:
        cell.close()


def _top_centre_pixel(cell: Workcell) -> tuple[np.ndarray, np.ndarray]:
    """The first block's top-face pixels' centroid (from the segmentation, top face only by the mask's
    brightest part is too fragile; the block is seen from straight above, so its mask's centroid is near its
    top-face centre) and the block's truth."""
    seg = cell.render_segmentation()
    b = cell.ground_truth().blocks[0]
    v, u = np.nonzero(seg == b.name)
    return np.array([u.mean(), v.mean()]), b


def test_intrinsics_error_moves_a_known_point_as_predicted():
    shift = CameraErrors(focal_scale=(1.03, 1.03), principal_shift_px=(6.0, 6.0))
    base = _cell(Errors(level="realistic"), blocks=1, labels=["red"])
    moved = _cell(Errors(level="realistic", camera=shift), blocks=1, labels=["red"])
    try:
        p0, b = _top_centre_pixel(base)
        p1, _ = _top_centre_pixel(moved)
        gt = moved.ground_truth()
        T = np.linalg.inv(gt.T_world_cam)
        top = b.position + np.array([0, 0, b.size / 2])
        x = T[:3, :3] @ top + T[:3, 3]
        n = x[:2] / x[2]
        K = gt.K
        predicted = np.array([K[0, 0] * n[0] + K[0, 2], K[1, 1] * n[1] + K[1, 2]])
        predicted0 = np.array([450.0 * n[0] + 320.0, 450.0 * n[1] + 240.0])
        np.testing.assert_allclose(p1 - p0, predicted - predicted0, atol=0.6)
        assert np.linalg.norm(predicted - predicted0) > 5
    finally:
        base.close()
        moved.close()


def _mean_work_area_grey(cell: Workcell) -> float:
    img = cell.render_wrist().astype(float)
    return float(img[200:280, 260:380].mean())


def test_light_intensity_scales_the_rendered_brightness():
    dim = _cell(Errors(level="realistic", look=SceneLook(light_intensity=0.6)), blocks=0)
    full = _cell(Errors(level="realistic", look=SceneLook(light_intensity=1.0)), blocks=0)
    try:
        ratio = _mean_work_area_grey(dim) / _mean_work_area_grey(full)
        assert ratio == pytest.approx(0.6, abs=0.06)
    finally:
        dim.close()
        full.close()


def test_the_moving_shadow_darkens_part_of_the_frame_and_moves():
    e = ErrorModel.draw("realistic", 11)
    cell = _cell(e, blocks=0)
    try:
        a = cell.render_wrist().astype(float)
        cell.advance(3.0)
        b = cell.render_wrist().astype(float)
        plain = _cell(Errors(level="realistic", robot=e.robot, camera=e.camera,
                             look=SceneLook(light_intensity=e.look.light_intensity, light_rgb=e.look.light_rgb,
                                            textured_table=True)), blocks=0, seed=3)
        ref = plain.render_wrist().astype(float)
        plain.close()
        dark = (a.mean(axis=2) < 0.9 * ref.mean(axis=2)).mean()
        assert 0.02 < dark < 0.9
        assert np.abs(a - b).mean() > 0.5
    finally:
        cell.close()


def test_distractors_are_there_and_not_detected_as_blocks():
    from armsight.geometry.camera_model import CameraModel
    from armsight.geometry.table_mapping import TableMapping
    from armsight.vision.sorting_detector import SortingDetector

    e = ErrorModel.draw("realistic", 2)
    assert e.look.distractors
    cell = _cell(e, blocks=0)
    try:
        names = {cell.model.geom(i).name for i in range(cell.model.ngeom)}
        assert {d.name for d in e.look.distractors} <= names
        det = SortingDetector()
        det.set_camera(TableMapping(CameraModel(K=cell.K, D=cell.ground_truth().D, width=640, height=480),
                                    cell.T_world_cam()))
        assert det.detect(cell.render_wrist()) == []
    finally:
        cell.close()


def test_real_shades_are_not_clipped_to_the_thresholds():
    from armsight.config.catalogue import default_catalogue
    from armsight.sim.model.objects import block_rgb, block_shades
    from armsight.sim.scenario import layout_blocks

    cat = default_catalogue()

    placements = layout_blocks(ScenarioConfig(seed=1, blocks=12))
    rng = np.random.default_rng(0)
    ratios = []
    for _ in range(10):
        for name, rgb in block_shades(placements, rng, cat, real_spread=LEVEL_RANGES["realistic"].shade_spread).items():
            ratios.append(sum(rgb) / sum(block_rgb(name.split("_")[1], cat)))
    # The clipped draw keeps brightness within 0.88..1.1 of the base colour (and then only what stays inside
    # the thresholds); real shades spread wider.
    assert min(ratios) < 0.86 and max(ratios) > 1.12


def test_scene_json_keeps_the_truth_and_the_drawn_errors():
    from armsight.sim.scene_file import scene_dict

    e = ErrorModel.draw("realistic", 4)
    cell = _cell(e, blocks=2, seed=4)
    try:
        d = scene_dict(cell)
        assert d["realism"]["servo_offsets"] == {str(k): v for k, v in e.robot.servo_offsets.items()}
        np.testing.assert_allclose(d["camera"]["K"], e.camera.K_true(np.array([[450, 0, 320], [0, 450, 240],
                                                                               [0, 0, 1.0]])), atol=1e-6)
        assert d["camera"]["D"][0] != 0.0  # the real lens, not the shipped camera_info's
        assert cell.camera_info.D.tolist() == [0.0] * 5
        truth = cell.ground_truth().blocks
        np.testing.assert_allclose([b["position"] for b in d["blocks"]], [b.position for b in truth], atol=1e-8)
    finally:
        cell.close()


def test_an_arm_seed_keeps_the_arm_and_camera_and_changes_only_the_room():
    scene, arm = ErrorModel.draw("realistic", 11), ErrorModel.draw("realistic", 4)
    both = ErrorModel.draw("realistic", 11, arm_seed=4)
    assert both.robot.servo_offsets == arm.robot.servo_offsets and both.robot.link_deltas == arm.robot.link_deltas
    np.testing.assert_array_equal(both.robot.T_mount_error, arm.robot.T_mount_error)
    assert both.camera == arm.camera and both.look == scene.look and both.look != arm.look
    same = ErrorModel.draw("realistic", 4, arm_seed=4)  # its own seed: the plain draw
    assert same.robot.servo_offsets == arm.robot.servo_offsets and same.look == arm.look
    with _cell(None, seed=11, realism="realistic", arm_seed=4) as cell:
        assert cell.errors.robot.servo_offsets == arm.robot.servo_offsets
        np.testing.assert_allclose(cell.K, arm.camera.K_true(cell.camera_info.K))
