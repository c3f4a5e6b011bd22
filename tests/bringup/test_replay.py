"""A replay's pace: as fast as the app goes by default; at the recorded pace when others watch (``--transport
zenoh`` sets RunOptions.real_time; ``--fast`` opts out). The wall clock is this test's own, so nothing is timed."""

from __future__ import annotations

import pytest

import armsight.bringup.launch as launch
from armsight.apps import load_app
from armsight.bringup.launch import RunOptions
from armsight.bringup.replay import replay
from armsight.robot.profile_registry import get_profile
from tests.bringup.test_bag import _record


class FakeWall:
    """``time`` for launch.py's pacing: a wall clock that moves only when slept (the app takes no time)."""

    def __init__(self) -> None:
        self.t = 1000.0
        self.slept = 0.0

    def monotonic(self) -> float:
        return self.t

    def time(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.t += seconds
        self.slept += seconds


@pytest.fixture
def bag(tmp_path):
    _record(tmp_path / "bag", seconds=1.0)  # 10 frames at 10 Hz, stamps 0.1 .. 1.0
    return tmp_path / "bag"


@pytest.mark.parametrize("real_time", [False, True])
def test_a_replay_keeps_the_recorded_pace_only_when_asked(bag, monkeypatch, real_time):
    wall = FakeWall()
    monkeypatch.setattr(launch, "time", wall)
    result = replay(load_app("camera_view"), None, bag, get_profile("jetarm"),
                    RunOptions(quiet=True, real_time=real_time))
    assert result.summary["frames"] == 10 and result.summary["ended"] == "camera ended"
    if real_time:
        # at the recorded 10 Hz, from the replay's start (a period before the first frame) to the read past
        # the last frame (the camera's end): 11 periods
        assert wall.slept == pytest.approx(1.1)
    else:
        assert wall.slept == 0.0


def test_replay_on_zenoh_is_paced_unless_fast(bag, monkeypatch):
    import armsight.bringup.replay as replay_module
    from armsight.cli.main import main

    seen = []

    def capture(spec, settings, path, profile, options, transport=None):
        seen.append((options.real_time, transport.zenoh))
        return launch.RunResult(summary={}, app=None, graph=None, sim_seconds=0.0)  # type: ignore[arg-type]

    monkeypatch.setattr(replay_module, "replay", capture)
    for extra in ([], ["--transport", "zenoh"], ["--transport", "zenoh", "--fast"]):
        assert main(["replay", str(bag), "--app", "camera_view", *extra]) == 0
    assert seen == [(False, False), (True, True), (False, True)]
