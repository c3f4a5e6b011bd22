"""The moving-target carrier: a mocap body that scripted paths move, holding a cube, a tag block or a face."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armsight.config.lab_config import load_lab_config
from armsight.errors import ConfigError
from armsight.robot.profile_registry import get_profile
from armsight.sim.scenario import ScenarioConfig
from armsight.sim.workcell import Workcell

JETARM = get_profile("jetarm")


def _pixel(gt, p_world):
    T = np.linalg.inv(gt.T_world_cam)
    p = T[:3, :3] @ p_world + T[:3, 3]
    return np.round((gt.K @ (p / p[2]))[:2]).astype(int)


@pytest.mark.parametrize("target", ["green", "tag2"])
def test_carrier_moves_its_target_under_the_camera(target):
    w = Workcell(ScenarioConfig(seed=0, blocks=0, moving_target=target, overview_camera=False), profile=JETARM)
    try:
        for pos, yaw in [((0.15, 0.03, 0.015), 0.0), ((0.19, -0.04, 0.015), 30.0)]:
            w.set_carrier_pose(pos, yaw)
            gt = w.ground_truth()
            np.testing.assert_allclose(gt.target.position, pos, atol=1e-9)
            assert gt.target.yaw_deg == pytest.approx(yaw if target == "tag2" else ((yaw + 45) % 90 - 45))
            u, v = _pixel(gt, np.asarray(pos))
            assert w.render_segmentation()[v, u] == "carrier"
            img = w.render_wrist()
            if target == "green":
                lab = cv2.cvtColor(img, cv2.COLOR_BGR2LAB)
                green = load_lab_config()["green"]  # the vendor's defaults
                lo, hi = green.lower, green.upper
                uu, vv = _pixel(gt, np.asarray(pos) + [0, 0, 0.015])
                assert np.all(lab[vv, uu] >= lo) and np.all(lab[vv, uu] <= hi)
            else:
                det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11))
                _, ids, _ = det.detectMarkers(img)
                assert ids is not None and 2 in ids.ravel()
    finally:
        w.close()


def test_face_billboard_faces_a_forward_looking_camera():
    w = Workcell(ScenarioConfig(seed=0, blocks=0, moving_target="face", overview_camera=False), profile=JETARM)
    try:
        w.set_pose([500, 500, 500, 125, 500])  # tool level, camera looking along world +x
        w.set_carrier_pose((0.33, 0.0, 0.41), 0.0)
        gray = cv2.cvtColor(w.render_wrist(), cv2.COLOR_BGR2GRAY)
        cascade = cv2.CascadeClassifier(cv2.data.haarcascades + "haarcascade_frontalface_default.xml")
        faces = cascade.detectMultiScale(gray, 1.1, 4)
        assert len(faces) == 1
        x, y, fw, fh = faces[0]
        assert abs(x + fw / 2 - 320) < 60 and abs(y + fh / 2 - 240) < 80
    finally:
        w.close()


def test_no_carrier_without_a_moving_target():
    w = Workcell(ScenarioConfig(seed=0, blocks=1, overview_camera=False), profile=JETARM)
    try:
        assert w.ground_truth().target is None
        with pytest.raises(ConfigError):
            w.set_carrier_pose((0.1, 0.0, 0.015))
    finally:
        w.close()
