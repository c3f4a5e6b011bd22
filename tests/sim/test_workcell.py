"""The simulated workcell: model from the profile, bus servos, camera pose, rendering, ground truth, grasp."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from armsight.geometry.work_area import WORK_AREA_CENTRE
from armsight.robot.kinematics import camera_pose, fk_T_world_tool
from armsight.robot.pose_target import set_pose_target
from armsight.robot.profile_registry import get_profile
from armsight.sim import CALIBRATION_TAG_ID, CALIBRATION_TAG_SIZE
from armsight.sim.scenario import ScenarioConfig
from armsight.sim.workcell import Workcell

JETARM = get_profile("jetarm")

# Vendor default LAB thresholds (jetarm.md), 8-bit OpenCV LAB.
THRESHOLDS = {
    "red": ((9, 146, 146), (160, 187, 207)),
    "green": ((72, 49, 128), (203, 113, 197)),
    "blue": ((11, 115, 46), (172, 178, 117)),
}


@pytest.fixture(scope="module")
def cell():
    w = Workcell(ScenarioConfig(seed=3, blocks=6, labels=["red", "green", "blue", "tag1", "tag2", "tag3"]), JETARM)
    yield w
    w.close()


def project(K: np.ndarray, T_world_cam: np.ndarray, p_world: np.ndarray) -> np.ndarray:
    T_cam_world = np.linalg.inv(T_world_cam)
    p = T_cam_world[:3, :3] @ np.asarray(p_world, float) + T_cam_world[:3, 3]
    uv = K @ (p / p[2])
    return uv[:2]


def reach_pulses(x: float, z: float, pitch_deg: float = 80.0) -> list[int]:
    """Pulses that put the tool point at (x, 0, z) at this pitch (elbow up), for tests that need no IK."""
    L = JETARM.links
    p = math.radians(pitch_deg)
    rw = x - L.tool_length * math.cos(p)
    zw = z + L.tool_length * math.sin(p) - L.base_height
    d = math.hypot(rw, zw)
    a2 = math.atan2(zw, rw) + math.acos((L.link1**2 + d**2 - L.link2**2) / (2 * L.link1 * d))
    a3 = math.atan2(zw - L.link1 * math.sin(a2), rw - L.link1 * math.cos(a2))
    angles = np.array([0.0, -math.degrees(a2), math.degrees(a2 - a3), pitch_deg - 90 + math.degrees(a3), 0.0])
    assert JETARM.within_limits(angles)
    np.testing.assert_allclose(fk_T_world_tool(angles, profile=JETARM)[:3, 3], [x, 0.0, z], atol=1e-9)
    return [int(round(v)) for v in JETARM.pulses(angles)]


def test_model_joints_follow_the_profile(cell):
    m = cell.model
    for j in JETARM.joints:
        jid = m.joint(j.name).id
        lo, hi = np.degrees(m.jnt_range[jid])
        assert lo == pytest.approx(j.lower_deg - 0.2) and hi == pytest.approx(j.upper_deg + 0.2)
    assert m.nu == 7  # five joints and two fingers


def test_tool_site_and_camera_equal_forward_kinematics(cell):
    rng = np.random.default_rng(0)
    lo = np.array([j.lower_deg for j in JETARM.joints])
    hi = np.array([j.upper_deg for j in JETARM.joints])
    saved = cell.data.qpos.copy()
    try:
        for _ in range(20):
            a = rng.uniform(lo, hi)
            cell.data.qpos[cell._joint_qadr] = np.radians(a)
            np.testing.assert_allclose(cell.T_world_tool(), fk_T_world_tool(a, profile=JETARM), atol=1e-6)
            np.testing.assert_allclose(cell.T_world_cam(), camera_pose(a, profile=JETARM), atol=1e-6)
    finally:
        cell.data.qpos[:] = saved
        cell.set_pose(JETARM.poses.observation, settle_s=0.0)


def test_camera_info_is_the_pinhole_of_the_issue(cell):
    info = cell.camera_info
    assert (info.width, info.height) == (640, 480)
    np.testing.assert_allclose(info.K, [[450, 0, 320], [0, 450, 240], [0, 0, 1]])
    np.testing.assert_allclose(info.D, 0.0)


def test_pulses_read_back_after_a_move(cell):
    cell.set_pose(JETARM.poses.observation)
    target = [560, 470, 260, 120, 430]
    cell.bus.move(0.8, [(i + 1, p) for i, p in enumerate(target)] + [(10, 400)])
    cell.clock.sleep(1.3)
    got = cell.bus.read_positions([1, 2, 3, 4, 5, 10])
    for i, p in enumerate(target):
        assert abs(got[i + 1] - p) <= 2
    assert abs(got[10] - 400) <= 2
    cell.set_pose(JETARM.poses.observation)


def test_a_ramp_takes_its_duration(cell):
    cell.set_pose(JETARM.poses.observation)
    start = cell.bus.read_positions([1])[1]
    cell.bus.move(2.0, [(1, start + 200)])
    cell.clock.sleep(1.0)
    mid = cell.bus.read_positions([1])[1]
    assert abs(mid - (start + 100)) <= 10  # halfway, give or take the servo's tracking lag
    cell.clock.sleep(0.9)
    assert cell.bus.read_positions([1])[1] < start + 200 - 2
    cell.clock.sleep(0.4)
    assert abs(cell.bus.read_positions([1])[1] - (start + 200)) <= 2
    cell.set_pose(JETARM.poses.observation)


def test_speed_cap_stretches_a_too_short_move(cell):
    cell.set_pose(JETARM.poses.observation)
    cell.bus.move(0.02, [(1, 750)])  # 60 degrees: at about 0.2 s per 60 degrees it cannot be there at once
    cell.clock.sleep(0.1)
    assert cell.bus.read_positions([1])[1] < 700
    cell.clock.sleep(0.4)
    assert abs(cell.bus.read_positions([1])[1] - 750) <= 2
    cell.set_pose(JETARM.poses.observation)


def test_positions_come_from_the_joint_not_the_command(cell):
    cell.set_pose(JETARM.poses.observation)
    cell.bus.move(1.0, [(1, 800)])
    cell.clock.sleep(0.2)
    cell.bus.stop()
    p = cell.bus.read_positions([1])[1]
    cell.clock.sleep(0.5)
    assert 510 < p < 800 and abs(cell.bus.read_positions([1])[1] - p) <= 3
    cell.set_pose(JETARM.poses.observation)


def test_every_block_centre_projects_onto_its_own_pixels(cell):
    cell.set_pose(JETARM.poses.observation)
    gt = cell.ground_truth()
    seg = cell.render_segmentation()
    for b in gt.blocks:
        u, v = project(gt.K, gt.T_world_cam, b.position)
        assert 0 <= u < 640 and 0 <= v < 480
        assert seg[int(round(v)), int(round(u))] == b.name


def test_colour_cubes_render_inside_the_vendor_thresholds(cell):
    cell.set_pose(JETARM.poses.observation)
    gt = cell.ground_truth()
    lab = cv2.cvtColor(cell.render_wrist(), cv2.COLOR_BGR2LAB)
    for b in gt.blocks:
        if b.label not in THRESHOLDS:
            continue
        u, v = np.round(project(gt.K, gt.T_world_cam, b.position + [0, 0, b.size / 2])).astype(int)
        patch = lab[v - 3:v + 4, u - 3:u + 4].reshape(-1, 3)
        lo, hi = THRESHOLDS[b.label]
        assert np.all(patch >= lo) and np.all(patch <= hi), (b.label, patch.min(0), patch.max(0))


def _tag_detector() -> cv2.aruco.ArucoDetector:
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    return cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11), params)


def _calibration_tag_corners_world() -> np.ndarray:
    # The tag frame's x axis points to world -x and its y axis to world -y (turned 180 degrees about z);
    # OpenCV lists corners top-left, top-right, bottom-right, bottom-left: tag frame (-x,+y), (+x,+y), ...
    s = CALIBRATION_TAG_SIZE / 2
    cx, cy, _ = WORK_AREA_CENTRE
    z = 0.0006
    return np.array([(cx + s, cy - s, z), (cx - s, cy - s, z), (cx - s, cy + s, z), (cx + s, cy + s, z)])


@pytest.mark.parametrize("lens_distortion", [False, True])
def test_calibration_tag_is_seen_where_it_lies(lens_distortion):
    w = Workcell(ScenarioConfig(seed=0, blocks=0, calibration_tag=True, lens_distortion=lens_distortion,
                                overview_camera=False), profile=JETARM)
    try:
        det = _tag_detector()
        corners, ids, _ = det.detectMarkers(w.render_wrist())
        assert ids is not None and list(ids.ravel()) == [CALIBRATION_TAG_ID]
        # A known 3D point projects (with the camera info's K and D) onto the pixel where it is rendered.
        info = w.camera_info
        assert np.any(info.D != 0) == lens_distortion
        T_cam_world = np.linalg.inv(w.T_world_cam())
        rvec, _ = cv2.Rodrigues(T_cam_world[:3, :3])
        expected, _ = cv2.projectPoints(_calibration_tag_corners_world(), rvec, T_cam_world[:3, 3], info.K, info.D)
        np.testing.assert_allclose(corners[0][0], expected.reshape(4, 2), atol=0.5)
        # solvePnP on the detected corners recovers the tag's true pose in the camera frame.
        s = CALIBRATION_TAG_SIZE / 2
        obj = np.array([[-s, s, 0], [s, s, 0], [s, -s, 0], [-s, -s, 0]])
        ok, rv, tv = cv2.solvePnP(obj, corners[0][0], info.K, info.D, flags=cv2.SOLVEPNP_IPPE_SQUARE)
        T_cam_tag = T_cam_world @ w.T_world_calibration_tag()
        assert ok and np.linalg.norm(tv.ravel() - T_cam_tag[:3, 3]) < 0.001
        # (A tenth of a pixel on a 100-pixel tag tilts the recovered plane by a degree or two.)
        np.testing.assert_allclose(cv2.Rodrigues(rv)[0], T_cam_tag[:3, :3], atol=0.06)
        w.set_calibration_tag(False)
        _, ids, _ = det.detectMarkers(w.render_wrist())
        assert ids is None or CALIBRATION_TAG_ID not in ids.ravel()
    finally:
        w.close()


def test_tag_blocks_carry_their_ids_on_top(cell):
    cell.set_pose(JETARM.poses.observation)
    corners, ids, _ = _tag_detector().detectMarkers(cell.render_wrist())
    assert ids is not None and sorted(ids.ravel().tolist()) == [1, 2, 3]
    gt = cell.ground_truth()
    for b in gt.blocks:
        if not b.label.startswith("tag"):
            continue
        c = corners[list(ids.ravel()).index(int(b.label[3:]))][0]
        # The tag's centre is the top face's centre, and its x axis (top-left to top-right) the block's yaw.
        np.testing.assert_allclose(c.mean(axis=0), project(gt.K, gt.T_world_cam, b.position + [0, 0, b.size / 2]),
                                   atol=1.0)
        x_axis_world = np.array([math.cos(math.radians(b.yaw_deg)), math.sin(math.radians(b.yaw_deg)), 0.0])
        top = b.position + [0, 0, b.size / 2]
        d_img = project(gt.K, gt.T_world_cam, top + 0.01 * x_axis_world) - project(gt.K, gt.T_world_cam, top)
        d_tag = c[1] - c[0]
        cos = float(d_img @ d_tag / np.linalg.norm(d_img) / np.linalg.norm(d_tag))
        assert cos > 0.99


def test_grasp_at_540_holds_a_lifted_cube():
    w = Workcell(ScenarioConfig(seed=0, labels=["red"], overview_camera=False), profile=JETARM)
    try:
        x = 0.17
        w.place_block("block0_red", (x, 0.0, 0.015), 0.0)
        w.set_pose(reach_pulses(x, 0.07), gripper=200)
        w.bus.move(1.0, [(i + 1, p) for i, p in enumerate(reach_pulses(x, 0.013))])
        w.clock.sleep(1.3)
        w.bus.move(0.5, [(10, 540)])
        w.clock.sleep(0.8)

        def block_in_tool() -> np.ndarray:
            gt = w.ground_truth()
            T_tool_world = np.linalg.inv(w.T_world_tool())
            return T_tool_world[:3, :3] @ gt.blocks[0].position + T_tool_world[:3, 3]

        held = block_in_tool()
        w.bus.move(1.0, [(i + 1, p) for i, p in enumerate(reach_pulses(x, 0.113))])
        w.clock.sleep(1.2)
        assert w.ground_truth().blocks[0].position[2] > 0.015 + 0.09  # lifted with the tool
        w.clock.sleep(5.0)
        assert np.linalg.norm(block_in_tool() - held) < 0.002
    finally:
        w.close()


def test_the_model_follows_another_profile_too():
    rail = get_profile("jetarm_rail")
    w = Workcell(ScenarioConfig(seed=0, blocks=0, overview_camera=False), profile=rail)
    try:
        a = rail.angles_deg(rail.poses.observation)
        np.testing.assert_allclose(w.joint_angles_deg(), a, atol=0.01)
        np.testing.assert_allclose(w.T_world_cam(), camera_pose(a, rail), atol=1e-4)
    finally:
        w.close()


def test_the_forearm_sweeping_through_a_block_knocks_it_away():
    # The arm reaching out low with its forearm nearly vertical (the wrist 2 cm above the table) turns on its
    # base through a cube standing under the forearm, well inside the fingers' reach: the links push it.
    w = Workcell(ScenarioConfig(seed=0, labels=["red"], overview_camera=False), profile=JETARM)
    try:
        low = set_pose_target((0.30, 0.0, 0.02), 0, (0, 0), 1, JETARM.poses.home, profile=JETARM)
        assert low.reachable
        start = [JETARM.pulses([-35.0, *low.angles_deg[1:]])[0], *low.pulses[1:]]
        end = [JETARM.pulses([35.0, *low.angles_deg[1:]])[0], *low.pulses[1:]]
        w.place_block("block0_red", (0.13, 0.0, 0.015), 0.0)
        w.set_pose([int(round(p)) for p in start], gripper=200, settle_s=0.3)
        before = w.ground_truth().blocks[0]
        m, d = w.model, w.data
        block = m.body("block0_red").id
        pads = {m.geom("pad_left").id, m.geom("pad_right").id}
        base = m.body("base").id
        touched: set[str] = set()
        w.bus.move(2.0, [(1, int(round(end[0])))])
        for _ in range(25):
            w.clock.sleep(0.1)
            for c in d.contact[:d.ncon]:
                g = {int(c.geom1), int(c.geom2)}
                if any(m.geom_bodyid[i] == block for i in g):
                    touched |= {m.geom(i).name for i in g if m.body_rootid[m.geom_bodyid[i]] == base}
        after = w.ground_truth().blocks[0]
        assert touched and not touched & {m.geom(i).name for i in pads}
        assert touched & {"forearm", "wrist_servo", "hand"}
        moved = np.linalg.norm(after.position[:2] - before.position[:2])
        R = d.xmat[block].reshape(3, 3)
        tipped = math.degrees(math.acos(min(1.0, abs(float(R[2, 2])))))
        assert moved > 0.02 or tipped > 20.0
    finally:
        w.close()


def test_a_renderer_with_a_buffer_of_its_own_size_draws_the_same_pixels():
    # Each renderer's offscreen buffer is its render's size (less to clear every frame); the pixels are those of
    # a renderer with the model's full-size buffer, frame after frame while the arm moves.
    import mujoco

    w = Workcell(ScenarioConfig(seed=5, blocks=6, calibration_tag=True, light_variation=True), JETARM)
    try:
        full = mujoco.Renderer(w.model, height=480, width=640)
        full.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
        try:
            assert (w.model.vis.global_.offwidth, w.model.vis.global_.offheight) > (640, 480)
            w.bus.move(0.5, list(zip(JETARM.arm_servo_ids, JETARM.poses.home, strict=True)))
            for _ in range(4):
                w.advance(0.15)
                ours = w.render_pinhole_wrist()
                full.update_scene(w.data, camera=w._wrist_cam_id, scene_option=w._wrist_opt)
                assert np.array_equal(ours, cv2.cvtColor(full.render(), cv2.COLOR_RGB2BGR))
            assert w._renderers["wrist"]._mjr_context.offWidth == 640
        finally:
            full.close()
    finally:
        w.close()
