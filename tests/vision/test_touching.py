import numpy as np
import pytest

from armsight.config.lab_config import load_lab_config
from armsight.vision.color_detect import blobs_in_mask, blur_to_lab, color_mask
from armsight.vision.top_face import PlaneView, TopFaceFitter
from armsight.vision.touching import split_by_size, split_by_watershed

from .synth import render, sim_view, top_center_px

LAB = load_lab_config()
VIEW = PlaneView.make(sim_view(), 0.03)
FITTER = TopFaceFitter(0.03, pair_gap=0.0002)
# The synthetic renderer's side faces always pass the thresholds: the exact inversion applies.
EXACT = TopFaceFitter(0.03, pair_gap=0.0002, sides="in_mask")


def _pair(label, x, y, yaw, quarter):
    ang = np.radians(yaw) + np.pi / 2 * quarter
    d = 0.0302
    return [(label, x, y, yaw), (label, x + d * np.cos(ang), y + d * np.sin(ang), yaw)]


def _mask(img, label):
    return color_mask(blur_to_lab(img), LAB[label])


@pytest.mark.parametrize("label, x, y, yaw, quarter", [
    ("red", 0.15, 0.0, 10.0, 0), ("green", 0.13, 0.05, -30.0, 1), ("blue", 0.19, -0.04, 44.0, 2),
    ("red", 0.2, 0.06, -5.0, 3), ("blue", 0.12, -0.05, 25.0, 1),
])
def test_touching_pair_splits_into_two_right_centres(label, x, y, yaw, quarter):
    cubes = _pair(label, x, y, yaw, quarter)
    mask = _mask(render(cubes), label)
    blobs = blobs_in_mask(mask, 500, 1e9, largest_only=False)
    assert len(blobs) == 1  # the mask really merged them
    want = np.array([top_center_px(c[1], c[2]) for c in cubes])
    # the default fitter does not know whether side faces are in the mask (an interval on the near side)
    for fitter, tol in ((EXACT, 1.5), (FITTER, 2.0)):
        fit = fitter.fit(blobs[0].contour, VIEW)
        assert fit.count == 2
        got = VIEW.to_image(fit.centers)
        err = min(np.linalg.norm(got - want, axis=1).max(), np.linalg.norm(got[::-1] - want, axis=1).max())
        assert err < tol


def test_single_block_is_not_split():
    for x, y, yaw in [(0.12, 0.07, 40.0), (0.21, -0.06, -20.0), (0.1655, 0.009, 0.0)]:
        mask = _mask(render([("green", x, y, yaw)]), "green")
        for fitter, tol in ((EXACT, 1.5), (FITTER, 2.0)):
            fit = fitter.fit(blobs_in_mask(mask)[0].contour, VIEW)
            assert fit.count == 1
            assert np.linalg.norm(VIEW.to_image(fit.centers)[0] - top_center_px(x, y)) < tol


def test_top_face_fit_with_side_faces_out_of_the_mask():
    # only the top faces drawn: the raw outline is the top face
    only_top = TopFaceFitter(0.03, sides="out_of_mask")
    for x, y, yaw in [(0.12, 0.07, 40.0), (0.21, -0.06, -20.0)]:
        mask = _mask(render([("red", x, y, yaw)], sides=False), "red")
        for fitter in (only_top, FITTER):
            fit = fitter.fit(blobs_in_mask(mask)[0].contour, VIEW)
            assert np.linalg.norm(VIEW.to_image(fit.centers)[0] - top_center_px(x, y)) < 1.0
            assert abs(((np.degrees(fit.yaw) - yaw) + 45) % 90 - 45) < 1.0


def test_split_by_size_without_camera_model():
    # seen from straight above, no side faces: a 1x2 rectangle of two 60 px squares
    import cv2

    mask = np.zeros((300, 300), np.uint8)
    pts = cv2.boxPoints(((150, 150), (120, 60), 20.0))
    cv2.fillConvexPoly(mask, np.round(pts).astype(np.int32), 255)
    blob = blobs_in_mask(mask)[0]
    halves = split_by_size(blob, single_area_px=3600)
    assert len(halves) == 2
    u = np.array([np.cos(np.radians(20)), np.sin(np.radians(20))])
    want = [np.array([150, 150]) + 30 * u, np.array([150, 150]) - 30 * u]
    got = sorted([np.array(h.center) for h in halves], key=lambda c: -c[0])
    assert all(np.linalg.norm(g - w) < 1.5 for g, w in zip(got, want, strict=True))
    assert split_by_size(blob, single_area_px=7200) == [blob]


def test_watershed_separates_blocks_meeting_at_an_angle():
    import cv2

    mask = np.zeros((300, 300), np.uint8)
    for c, ang in (((120, 150), 0.0), ((190, 152), 30.0)):
        cv2.fillConvexPoly(mask, np.round(cv2.boxPoints((c, (60, 60), ang))).astype(np.int32), 255)
    assert len(blobs_in_mask(mask)) == 1
    parts = split_by_watershed(mask, single_side_px=60)
    assert len(parts) == 2
    centres = sorted(p.center for p in parts)
    assert abs(centres[0][0] - 120) < 5 and abs(centres[1][0] - 190) < 5
