"""The dashboard's plots: the sorting timeline from the app's events and detections, the tracking error
from a tracking app's per-frame records."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np
import pytest

from armsight.graph.messages import ObjectInfo
from armsight.web.timeline import SortingTimeline, TrackingErrors


def located(label: str, xyz: tuple[float, float, float] | None) -> ObjectInfo:
    if xyz is None:
        return ObjectInfo(label=label, kind="color")
    return ObjectInfo(label=label, kind="color", position_valid=True, position=np.array(xyz))


def test_a_block_is_seen_then_picked_then_placed_with_durations():
    tl = SortingTimeline()
    tl.on_objects(1.0, [located("red", (0.10, 0.05, 0.015)), located("blue", (0.15, 0.00, 0.015)),
                        located("green", None)])  # not located: no sighting
    tl.on_objects(1.5, [located("red", (0.101, 0.05, 0.015))])  # the same block
    tl.on_event({"t": 2.0, "event": "pick", "block": 1, "label": "red", "position": [0.1005, 0.05, 0.015],
                 "attempt": 1})
    tl.on_event({"t": 5.5, "event": "placed", "block": 1, "label": "red"})
    tl.on_event({"t": 6.0, "event": "pick", "block": 2, "label": "blue", "position": [0.15, 0.0, 0.015]})
    tl.on_event({"t": 7.0, "event": "slipped", "block": 2, "label": "blue", "attempt": 1})
    tl.on_event({"t": 9.0, "event": "skipped", "block": 2, "label": "blue", "reason": "slipped 3 times"})
    tl.on_event({"t": 9.5, "event": "done", "placed": 1})
    red, blue = tl.rows()
    assert (red["seen"], red["picked"], red["placed"], red["result"]) == (1.0, 2.0, 5.5, "placed")
    assert red["wait_s"] == pytest.approx(1.0) and red["pick_place_s"] == pytest.approx(3.5)
    assert (blue["seen"], blue["result"], blue["reason"]) == (1.0, "skipped", "slipped 3 times")
    assert "pick_place_s" not in blue


@dataclass
class Rec:
    stamp: float
    center: tuple[float, float] | None


@dataclass
class State:
    frames: int = 0
    records: deque = field(default_factory=lambda: deque(maxlen=3))


def test_tracking_errors_are_pixels_from_the_centre_and_none_when_lost():
    st, errs = State(), TrackingErrors()
    for i, c in enumerate([(330.0, 240.0), None, (320.0, 280.0), (323.0, 244.0), (320.0, 240.0)]):
        st.frames += 1
        st.records.append(Rec(i * 0.1, c))
        if i in (1, 4):
            errs.update(st, (640, 480))
    # each look takes the frames since the last one, in order
    assert [p[1] for p in errs.since(0)] == [10.0, None, 40.0, 5.0, 0.0]
    assert errs.since(3) == [(0.3, 5.0), (0.4, 0.0)]
    assert errs.seq == 5
