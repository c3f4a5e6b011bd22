import numpy as np

from armsight.geometry.transforms import invert_T, transform_points
from armsight.vision.apriltags import TagDetector, diagonal_intersection, generate_tag, tag_pose

from .synth import K_SIM, T_OBS, render, top_center_px


def test_generated_tag_id_and_corners():
    tag = generate_tag(3, 80, border_cells=2)  # black square 80 px, 20 px white margin
    img = np.full((480, 640), 200, np.uint8)
    img[100:100 + tag.shape[0], 200:200 + tag.shape[1]] = tag
    dets = TagDetector().detect(img)
    assert [d.id for d in dets] == [3]
    # the black square covers pixels 220..299: its edges lie at 219.5 and 299.5 in OpenCV's convention
    want = np.array([[219.5, 119.5], [299.5, 119.5], [299.5, 199.5], [219.5, 199.5]])
    assert np.abs(dets[0].corners - want).max() < 0.3
    assert np.allclose(dets[0].center, (259.5, 159.5), atol=0.2)
    assert dets[0].label == "tag3"


def test_roi_keeps_full_image_coordinates_and_filters_ids():
    tag = generate_tag(1, 64, border_cells=2)
    img = np.full((480, 640, 3), 200, np.uint8)
    img[300:300 + tag.shape[0], 400:400 + tag.shape[1]] = tag[:, :, None]
    full = TagDetector().detect(img)
    crop = TagDetector().detect(img, roi=(350, 250, 200, 200))
    assert np.allclose(full[0].corners, crop[0].corners, atol=1e-3)
    assert TagDetector(ids={2, 3}).detect(img) == []


def test_rendered_tag_pose_distance_within_one_percent():
    det = TagDetector()
    for x, y, yaw in [(0.1655, 0.009, 0.0), (0.13, 0.06, 35.0), (0.21, -0.06, -120.0)]:
        img = render([("tag2", x, y, yaw)])
        d = det.detect(img, tag_size=0.025, K=K_SIM)[0]
        true = np.linalg.norm(transform_points(invert_T(T_OBS), np.array([x, y, 0.03])))
        assert abs(d.distance - true) / true < 0.01
        assert np.linalg.norm(np.array(d.center) - top_center_px(x, y)) < 0.5
        # the tag's normal points back at the camera
        assert d.T_cam_tag[2, 2] < -0.9
        assert d.reprojection_error_px < 0.5


def test_diagonal_intersection_and_pose_of_exact_projection():
    T = np.eye(4)
    T[:3, 3] = (0.01, -0.02, 0.3)
    from armsight.vision.apriltags import tag_object_points

    obj = tag_object_points(0.05)
    cam = obj + T[:3, 3]
    px = (cam[:, :2] / cam[:, 2:3]) * 450 + (320, 240)
    assert np.allclose(diagonal_intersection(px), (0.01 / 0.3 * 450 + 320, -0.02 / 0.3 * 450 + 240))
    Tp, err = tag_pose(px, 0.05, K_SIM)
    assert np.allclose(Tp[:3, 3], T[:3, 3], atol=1e-6) and err < 1e-6
