"""The remote app's clock: it follows /clock, wakes for work, says when /clock stops and gives up in the end;
and --robot remote's refusals."""

import io
import threading
import time

import pytest

from armsight.bringup.remote_world import RemoteClock, WorldLost, open_remote_world
from armsight.bringup.transport_options import TransportOptions
from armsight.bringup.world import WorldOptions
from armsight.errors import ConfigError
from armsight.graph import Graph
from armsight.robot.profile_registry import get_profile


def feed(clock: RemoteClock, times, every: float = 0.01) -> threading.Thread:
    def run():
        for t in times:
            time.sleep(every)
            clock.set_time(t)

    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th


def test_sleep_returns_once_clock_has_moved_on_and_time_never_goes_back():
    clock = RemoteClock(simulated=True)
    clock.set_time(1.0)
    th = feed(clock, [1.1, 1.2, 1.15, 1.3, 1.4, 1.5])
    clock.sleep(0.25)
    assert clock.now() >= 1.25
    th.join()
    assert clock.now() == 1.5


def test_work_arriving_ends_the_wait_early():
    clock = RemoteClock(simulated=True)
    clock.set_time(2.0)
    threading.Timer(0.05, clock.wake).start()
    clock.sleep(100.0)  # would never end: /clock does not move
    assert clock.now() == 2.0


def test_a_wake_whose_work_was_already_handled_runs_no_task_before_its_time():
    # Under load, work arriving while the executor spins wakes the clock although that spin delivers it: the
    # wait that follows returns at once with nothing to do. A pick's steps (``yield duration``) then went on
    # at once, a move before its ramp had ended (the descent began before the arm was above the block; the
    # check at the grasp read an arm still on its way down: "blocked").
    clock = RemoteClock(simulated=True)
    clock.set_time(5.0)
    g = Graph(clock)
    stepped = []

    def pick():
        for _ in range(3):
            clock.wake()  # an arrival this very spin handles (a servo state, a frame)
            yield 0.2
            stepped.append(clock.now())

    g.create_node("app").create_task(pick(), "pick")
    th = feed(clock, [5.0 + 0.01 * k for k in range(1, 101)])  # the world's /clock, 10 ms a tick
    g.run(until=5.7)
    th.join()
    assert len(stepped) == 3
    # Each step came once the world's clock had moved the step's 0.2 s on from the one before.
    assert all(b - a >= 0.2 - 1e-9 for a, b in zip([5.0, *stepped[:-1]], stepped, strict=True)), stepped


def test_a_silent_clock_is_said_then_the_run_ends():
    err = io.StringIO()
    clock = RemoteClock(simulated=True, err=err, stall_after=0.1, lost_after=0.4)
    clock.set_time(3.0)
    with pytest.raises(WorldLost, match="no /clock"):
        clock.sleep(1.0)
    assert "no /clock from the world's nodes" in err.getvalue() and clock.stalls == 1


def test_a_clock_that_comes_back_is_said_and_the_wait_goes_on():
    err = io.StringIO()
    clock = RemoteClock(simulated=True, err=err, stall_after=0.1, lost_after=30.0)
    clock.set_time(0.0)
    threading.Timer(0.4, lambda: [clock.set_time(t) for t in (0.1, 0.2, 0.6)]).start()
    clock.sleep(0.5)
    assert clock.now() >= 0.5
    text = err.getvalue()
    assert "no /clock" in text and "the world's clock is back" in text


def test_remote_needs_the_zenoh_transport_and_no_camera():
    base = dict(profile=get_profile("jetarm"), robot="remote")
    with pytest.raises(ConfigError, match="--transport zenoh"):
        open_remote_world(WorldOptions(**base))
    with pytest.raises(ConfigError, match="drop --camera"):
        open_remote_world(WorldOptions(**base, camera="usb:0", transport=TransportOptions("zenoh")))
