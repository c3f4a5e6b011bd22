import cv2
import numpy as np

from armsight.config.lab_config import load_lab_config
from armsight.vision.blob import normalize_yaw_deg
from armsight.vision.color_detect import blur_to_lab, color_mask, detect_color, detect_colors

RED = (40, 30, 180)  # BGR inside the vendor's red LAB box
BLUE = (180, 70, 20)


def _scene(rects, shape=(480, 640)):
    img = np.full(shape + (3,), 230, np.uint8)
    for (cx, cy), (w, h), ang, col in rects:
        pts = cv2.boxPoints(((cx, cy), (w, h), ang))
        cv2.fillConvexPoly(img, np.round(pts * 16).astype(np.int32), col, cv2.LINE_AA, shift=4)
    return img


def test_rotated_rectangle_gives_centre_and_angle():
    cfg = load_lab_config()
    for ang in (-40.0, -10.0, 0.0, 25.0, 44.0, 70.0):
        img = _scene([((321.5, 233.25), (80, 60), ang, RED)])
        res = detect_color(img, cfg["red"])
        b = res.blob
        assert b is not None
        assert abs(b.center[0] - 321.5) < 0.6 and abs(b.center[1] - 233.25) < 0.6
        assert abs(normalize_yaw_deg(b.yaw_deg - ang)) < 1.5
        assert -45.0 <= b.yaw_deg < 45.0
        assert abs(b.area - 80 * 60) < 0.06 * 80 * 60
        assert res.mask.shape == img.shape[:2] and res.mask.dtype == np.uint8


def test_area_gate_and_largest_only():
    cfg = load_lab_config()
    img = _scene([((100, 100), (30, 30), 0, RED), ((400, 300), (60, 60), 10, RED)])
    assert detect_color(img, cfg["red"], min_area=2000).blob.center[0] > 300  # the big one
    assert detect_color(img, cfg["red"], min_area=4000).blob is None  # largest fails: nothing
    assert detect_color(img, cfg["red"], min_area=0, max_area=2000).blobs == []
    both = detect_color(img, cfg["red"], min_area=500, max_area=7000, largest_only=False)
    assert len(both.blobs) == 2 and both.blobs[0].area > both.blobs[1].area


def test_erode_then_dilate_removes_speckle():
    cfg = load_lab_config()
    img = _scene([((300, 200), (50, 50), 0, RED)])
    img[50, 50] = RED
    mask = color_mask(blur_to_lab(img), cfg["red"])
    assert mask[50, 50] == 0 and mask[200, 300] == 255


def test_multi_colour_pass_equals_single_colour_calls():
    cfg = load_lab_config()
    img = _scene([((200, 200), (60, 50), 15, RED), ((450, 300), (70, 70), -30, BLUE)])
    many = detect_colors(img, cfg.select(["red", "green", "blue"]))
    for name in ("red", "green", "blue"):
        one = detect_color(img, cfg[name])
        assert np.array_equal(one.mask, many[name].mask)
        assert (one.blob is None) == (many[name].blob is None)
    assert many["green"].blob is None
    assert abs(many["blue"].blob.center[0] - 450) < 0.6
