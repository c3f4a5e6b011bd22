import numpy as np

from armsight.geometry.work_area import (
    WORK_AREA_CENTRE,
    WORK_AREA_SIZE,
    in_work_area,
    point_in_work_area,
    work_area_corners,
)


def test_corners_span_the_area_counter_clockwise():
    c = work_area_corners()
    assert np.allclose(c.mean(axis=0), WORK_AREA_CENTRE)
    assert np.allclose(c.max(axis=0)[:2] - c.min(axis=0)[:2], WORK_AREA_SIZE)
    d = np.diff(np.vstack([c, c[:1]])[:, :2], axis=0)
    assert (d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1) > 0).all()


def test_inside_with_a_margin():
    cx, cy, _ = WORK_AREA_CENTRE
    edge = (cx + WORK_AREA_SIZE[0] / 2 - 0.002, cy)
    assert in_work_area((cx, cy)) and in_work_area(edge)
    assert not in_work_area(edge, margin=0.004)
    assert in_work_area((cx + WORK_AREA_SIZE[0] / 2 + 0.002, cy), margin=-0.003)
    assert not in_work_area(np.array([[cx, cy], [cx, cy + WORK_AREA_SIZE[1]]]))


def test_point_in_work_area_agrees_with_in_work_area():
    rng = np.random.default_rng(3)
    cx, cy, _ = WORK_AREA_CENTRE
    for x, y in rng.uniform(-0.2, 0.2, (400, 2)) + (cx, cy):
        for margin in (0.0, 0.0125, -0.0125):
            assert point_in_work_area(x, y, margin) == in_work_area((x, y), margin)
