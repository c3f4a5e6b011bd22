import pytest

from armsight.apps.color_sorting import WORK_AREA_MARGIN_M, ColorSorting, Settings, split_on_work_area
from armsight.config.catalogue import default_catalogue
from armsight.geometry.work_area import WORK_AREA_CENTRE, WORK_AREA_HALF_SIZE
from armsight.vision.table_objects import TableObject

CX, CY, _ = WORK_AREA_CENTRE
HX, HY = WORK_AREA_HALF_SIZE
EDGE_X = CX + HX  # the far edge (along x)
SIDE_Y = CY - HY  # the right-hand edge (along y)


def seen(label, x, y):
    return TableObject(label, "color", (0.0, 0.0), 0.0, (), (x, y, 0.015), 0.0)


def test_the_margin_is_half_a_block():
    assert WORK_AREA_MARGIN_M == pytest.approx(default_catalogue().block_size / 2)


def test_a_detection_just_outside_the_work_area_is_ignored_and_one_on_its_edge_kept():
    inside = seen("red", CX, CY)
    on_edge = seen("green", EDGE_X, CY)  # a block lying across the edge: its centre on it
    half_out = seen("blue", CX, SIDE_Y - WORK_AREA_MARGIN_M + 0.001)
    just_outside = seen("red", EDGE_X + WORK_AREA_MARGIN_M + 0.002, CY)
    off_side = seen("green", CX, SIDE_Y - WORK_AREA_MARGIN_M - 0.002)
    on, off = split_on_work_area([just_outside, inside, off_side, on_edge, half_out])
    assert on == [inside, on_edge, half_out]
    assert off == [just_outside, off_side]


def test_a_distractor_beside_the_work_area_is_ignored():
    # One of the spots where a realistic scene stands a distractor (a purple pen holder, say): 5 cm beside the
    # work area's right-hand edge.
    on, off = split_on_work_area([seen("blue", 0.165, -0.125)])
    assert (on, len(off)) == ([], 1)


def test_without_a_margin_only_the_area_itself_counts():
    on, off = split_on_work_area([seen("red", EDGE_X - 0.001, CY), seen("red", EDGE_X + 0.001, CY)], margin=0.0)
    assert [o.position[0] for o in on] == [EDGE_X - 0.001] and len(off) == 1


def test_a_look_that_found_nothing_ends_after_its_idle_time_and_enough_frames():
    app = object.__new__(ColorSorting)  # the one method, without a graph
    app.s = Settings(stable_frames=10)
    app.frames = 11  # one frame since the look began at frame 10: it took the whole idle time (a slow set-up)
    assert not app._looked_long_enough(now=2.0, deadline=1.5, frames_from=10)
    app.frames = 20
    assert app._looked_long_enough(now=2.0, deadline=1.5, frames_from=10)
    assert not app._looked_long_enough(now=1.4, deadline=1.5, frames_from=10)
