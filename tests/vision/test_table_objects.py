import numpy as np
import pytest

from armsight.geometry.axis_correction import AxisCorrection
from armsight.vision.sorting_detector import Detection
from armsight.vision.table_objects import BlockDetector, TableObject, fold_yaw_deg, table_objects

from .synth import render, sim_view

SQUARE = np.array([[90.0, 90.0], [110.0, 90.0], [110.0, 110.0], [90.0, 110.0]])


def test_fold_yaw_keeps_a_cubes_yaw_in_minus_45_to_45():
    assert fold_yaw_deg(10.0) == pytest.approx(10.0)
    assert fold_yaw_deg(50.0) == pytest.approx(-40.0)
    assert fold_yaw_deg(-100.0) == pytest.approx(-10.0)
    assert fold_yaw_deg(45.0) == pytest.approx(-45.0)
    assert fold_yaw_deg(-45.0) == pytest.approx(-45.0)


def test_a_tags_corners_are_scaled_out_to_the_block_top_and_positions_are_block_centres():
    tag = Detection("tag2", (100.0, 100.0), 5.0, SQUARE, 400.0, np.array([0.2, 0.01, 0.03]), 100.0, tag_id=2)
    colour = Detection("red", (100.0, 100.0), -5.0, SQUARE, 400.0, np.array([0.15, -0.02, 0.03]), -30.0)
    unlocated = Detection("blue", (10.0, 10.0), 0.0, SQUARE, 400.0)
    out = table_objects([tag, colour, unlocated], block_size=0.03, tag_size=0.025)
    assert [o.label for o in out] == ["tag2", "red"] and [o.kind for o in out] == ["tag", "color"]
    t, c = out
    # 20 px tag sides become 24 px block sides (0.03 / 0.025) about the same centre; a colour face stays.
    assert np.allclose(t.corners_px, [[88, 88], [112, 88], [112, 112], [88, 112]])
    assert np.allclose(c.corners_px, SQUARE)
    assert t.position == pytest.approx((0.2, 0.01, 0.015)) and c.position == pytest.approx((0.15, -0.02, 0.015))
    assert t.yaw_deg == pytest.approx(10.0) and c.yaw_deg == pytest.approx(-30.0)
    assert (t.angle_deg, t.center_px) == (5.0, (100.0, 100.0))


def test_the_pixel_correction_applies_to_the_top_face_before_the_half_block_drop():
    d = Detection("green", (50.0, 60.0), 0.0, SQUARE, 400.0, np.array([0.1, 0.02, 0.03]), 0.0)
    corr = AxisCorrection(offset=np.array([0.01, -0.01, 0.0]), scale=np.array([2.0, 1.0, 1.0]))
    (o,) = table_objects([d], block_size=0.03, tag_size=0.025, correction=corr)
    assert o.position == pytest.approx((0.21, 0.01, 0.015))


def test_block_detector_locates_rendered_blocks_on_the_table():
    scene = [("red", 0.13, 0.055, 10.0), ("tag1", 0.2, 0.005, 75.0), ("green", 0.205, -0.055, -30.0)]
    det = BlockDetector(None, sim_view(), labels=("red", "green", "tag1"))
    found = det.detect(render(scene))
    assert all(isinstance(o, TableObject) for o in found)
    assert sorted(o.label for o in found) == ["green", "red", "tag1"]
    for label, x, y, yaw in scene:
        o = next(o for o in found if o.label == label)
        assert np.allclose(o.position, (x, y, 0.015), atol=1.5e-3)
        assert abs(fold_yaw_deg(o.yaw_deg - yaw)) < 1.5
        assert -45.0 <= o.yaw_deg < 45.0
    assert det.roi is not None
