import numpy as np

from armsight.geometry.transforms import invert_T, transform_points
from armsight.vision.apriltags import (
    TagDetector,
    diagonal_intersection,
    diagonal_intersections,
    generate_tag,
    tag_pose,
)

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


def _whole_family(params, ids, gray):
    """What the detector gave before it decoded against the wanted codes only: the whole family, then the id
    filter, by id (detectMarkers' order among equal ids)."""
    import cv2

    whole = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11), params)
    corners, found, _ = whole.detectMarkers(gray)
    found = [] if found is None else found.ravel().tolist()
    keep = sorted((k for k, i in enumerate(found) if i in ids), key=found.__getitem__)
    return [found[k] for k in keep], np.array([corners[k] for k in keep], dtype=np.float64).reshape(-1, 4, 2)


def _assert_as_whole_family(det, gray):
    ids, corners = det.detect_corners(gray)
    want_ids, want_corners = _whole_family(det.params, det.ids, gray)
    assert ids.tolist() == want_ids
    assert np.array_equal(corners, want_corners)  # bit for bit
    plain = det.detect(gray)
    assert [t.id for t in plain] == want_ids
    assert all(np.array_equal(t.corners, c) for t, c in zip(plain, corners, strict=True))
    return want_ids


def test_diagonal_intersections_are_the_one_quad_ones_exactly():
    """Many quads at once give each quad's diagonal_intersection bit for bit; a quad without a crossing (its
    diagonals parallel) gives its corners' mean, as numpy takes it."""
    rng = np.random.default_rng(9)
    quads = rng.uniform(0, 640, (200, 4, 2))
    quads[7] = [[1.0, 1.0], [2.0, 2.0], [3.0, 3.0], [4.0, 4.0]]  # all on one line
    got = diagonal_intersections(quads)
    assert got.shape == (200, 2)
    for q, c in zip(quads, got, strict=True):
        assert tuple(c.tolist()) == diagonal_intersection(q)
    assert got[7].tolist() == np.mean(quads[7], axis=0).tolist()
    assert diagonal_intersections(np.empty((0, 4, 2))).shape == (0, 2)


def test_wanted_codes_give_what_the_whole_family_gives_with_other_ids_about():
    """Tags of other ids in view (decoded by the whole family, then dropped; now not decoded at all): the wanted
    tags come out the same, bit for bit and in the same order."""
    from .synth import render

    scene = [("tag2", 0.15, 0.03, 10.0), ("tag5", 0.19, -0.04, -30.0), ("tag7", 0.13, -0.05, 55.0),
             ("tag2", 0.21, 0.05, 80.0), ("tag1", 0.17, -0.01, 0.0)]
    gray = render(scene)[:, :, 1].copy()
    assert _assert_as_whole_family(TagDetector(ids={2, 5}), gray) == [2, 2, 5]
    assert _assert_as_whole_family(TagDetector(ids={7, 600}), gray) == [7]  # 600 is no tag36h11 id
    assert TagDetector(ids={600}).detect(gray) == [] and len(TagDetector(ids=set()).detect_corners(gray)[0]) == 0
    assert sorted(t.id for t in TagDetector().detect(gray)) == [1, 2, 2, 5, 7]


def test_wanted_codes_give_what_the_whole_family_gives_on_bench_frames():
    """Simulated frames (nominal and harsh: dim light, a moving shadow), the sorting detector's parameters and
    region: the same ids and corners as the whole family, bit for bit (scripts/compare_tag_codes.py makes the
    big comparison)."""
    import cv2

    from armsight.bench.vision import _camera_for, render_frames
    from armsight.robot.profile_registry import get_profile
    from armsight.vision.sorting_detector import SortingDetector

    profile = get_profile("jetarm")
    det = SortingDetector()
    seen = 0
    for realism in ("nominal", "harsh"):
        for f in render_frames(2, profile, realism=realism):
            det.set_camera(_camera_for(f, "fk", profile))
            gray = cv2.cvtColor(det.roi.crop(f.image), cv2.COLOR_BGR2GRAY)
            seen += len(_assert_as_whole_family(det.tags, gray))
    assert seen >= 4
