import cv2
import numpy as np
import pytest

from armsight.geometry.camera_model import CameraModel
from armsight.geometry.perspective import (
    apply_homography,
    birds_eye_view,
    four_point_homography,
    four_point_transform,
    order_corners,
)
from armsight.geometry.table_mapping import TableMapping
from armsight.robot.kinematics import camera_pose_pulses
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")


def test_homography_maps_the_four_points():
    src = np.array([[10, 20], [300, 40], [280, 220], [30, 200]], dtype=float)
    dst = np.array([[0, 0], [200, 0], [200, 150], [0, 150]], dtype=float)
    H = four_point_homography(src, dst)
    assert apply_homography(H, src) == pytest.approx(dst, abs=1e-6)


def test_order_corners():
    pts = np.array([[300, 40], [30, 200], [10, 20], [280, 220]])
    assert order_corners(pts).tolist() == [[10, 20], [300, 40], [280, 220], [30, 200]]


def test_four_point_transform_rectifies_a_drawn_quad():
    img = np.zeros((240, 320, 3), np.uint8)
    quad = np.array([[60, 40], [250, 60], [270, 200], [40, 180]])
    cv2.fillConvexPoly(img, quad.astype(np.int32), (255, 255, 255))
    warped, H, Hinv = four_point_transform(img, quad[[2, 0, 3, 1]], size=(200, 100))
    assert warped.shape == (100, 200, 3)
    assert warped[5:-5, 5:-5].min() == 255  # the quad fills the whole output
    assert np.allclose(H @ Hinv, np.eye(3), atol=1e-9)


def test_birds_eye_view_puts_world_points_on_the_metric_grid():
    cam = CameraModel.pinhole(450, 450, 320, 240, 640, 480)
    mapping = TableMapping(cam, camera_pose_pulses(JETARM.poses.observation, JETARM))
    # draw dots at known table points, look from above, find them where the metric frame says
    img = np.full((480, 640, 3), 128, np.uint8)
    pts = np.array([[0.12, -0.05, 0.0], [0.20, 0.07, 0.0], [0.1655, 0.009, 0.0]])
    for u, v in mapping.world_to_pixel(pts):
        cv2.circle(img, (int(round(u)), int(round(v))), 4, (0, 0, 255), -1)
    view = birds_eye_view(img, mapping, px_per_m=2000, grid_step=None)
    assert view.image.shape[:2] == (int(round(0.15 * 2000)), int(round(0.187 * 2000)))
    red = (view.image[:, :, 2] > 200) & (view.image[:, :, 1] < 60)
    n, _, _, centroids = cv2.connectedComponentsWithStats(red.astype(np.uint8))
    found = view.view_to_world(centroids[1:])
    for p in pts:
        assert np.min(np.linalg.norm(found - p[:2], axis=1)) < 0.001  # within 1 mm
    with_grid = birds_eye_view(img, mapping, grid_step=0.01)
    assert (with_grid.image != view.image).any()
