"""A colour never seen is reported once, after the set time of frames; one seen once never is."""

from __future__ import annotations

from armsight.apps.sightings import Sightings
from armsight.config.lab_config import LabRange


class Log:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, text: str) -> None:
        self.lines.append(text)


def test_an_unseen_colour_is_reported_once_after_the_time_from_the_first_frame():
    s = Sightings({"red": None, "blue": None}, after_s=10.0)
    assert s.update(100.0, ["blue"]) == []  # the clock starts at the first frame, not at zero
    assert s.update(109.9, []) == []
    assert s.update(110.0, []) == ["red"]
    assert s.update(120.0, []) == []


def test_a_colour_seen_once_is_never_reported():
    s = Sightings({"red": None}, after_s=1.0)
    s.update(0.0, ["red"])
    assert s.update(50.0, []) == []


def test_zero_means_never():
    s = Sightings({"red": None}, after_s=0.0)
    assert s.update(0.0, []) == [] and s.update(1e6, []) == []


def test_the_message_names_the_range_and_what_to_do():
    log = Log()
    s = Sightings({"red": LabRange("red", (1, 2, 3), (4, 5, 6))}, after_s=2.0)
    s.note(0.0, [], log)
    s.note(2.5, [], log)
    (line,) = log.lines
    assert "red not seen in 2 s" in line and "min [1, 2, 3], max [4, 5, 6]" in line and "calibrate colors" in line
