"""``--robot remote``: the arm's nodes run elsewhere (``armsight bringup`` on the Jetson); the app runs here.

The world here has no bus and no camera: the app reaches the camera, the servo controller and the
kinematics service as topics and services over Zenoh, exactly as it does in one process. Before the app
starts, the world's nodes must answer their ``init_finish`` services (``/controller_manager/init_finish``,
``/kinematics/init_finish``; std_srvs/srv/Trigger), as the course's apps wait for them.

Time: when bringup runs the simulator it publishes ``/clock`` and this side follows it
(:class:`RemoteClock`): the app lives on simulated time as in one process. Without ``/clock`` (a real arm)
the clock is the wall's. Either way the clock's wait returns early when the graph has work (a frame, a
service's answer), so the app reacts at once. When ``/clock`` stops (the network dropped, bringup was
killed) the clock says so, waits, and ends the run once the world has been gone for ``lost_after`` seconds.
Whether bringup went away or the network dropped is :class:`~armsight.bringup.world_link.WorldLink`'s to
tell: the first ends the run at once, the second waits for the world to come back.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import TextIO

from armsight.bringup.init_finish_wait import wait_init_finish
from armsight.bringup.transport_options import TransportOptions, open_session
from armsight.bringup.world import World, WorldOptions
from armsight.bringup.world_link import LOST_AFTER_S, WorldLink, WorldLost, heartbeat_name
from armsight.errors import ConfigError

INIT_FINISH = ("/controller_manager/init_finish", "/kinematics/init_finish")
CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
SERVO_STATES = "/controller_manager/servo_states"
INIT_WAIT_S = 60.0  # how long a remote app waits for bringup's nodes to answer
CLOCK_WAIT_S = 2.0  # after init_finish: a /clock by then means simulated time
STALL_S = 2.0  # no /clock for this long (wall time): say so
__all__ = ["RemoteClock", "WorldLost", "open_remote_world", "wait_init_finish"]


class RemoteClock:
    """Time as another process publishes it on ``/clock`` (simulated), or the wall's (``simulated=False``).

    ``sleep(s)`` waits until the clock has moved ``s`` on, or until :meth:`wake` is called (the graph's
    transport calls it when work arrives), whichever comes first.
    """

    # For the executor: a sleep that returns with the time unchanged was woken for work, which may already
    # have been handled (it came while the last spin ran); it refused no sliver of time.
    wakes_for_work = True

    def __init__(self, simulated: bool, err: TextIO | None = None, lost_after: float = LOST_AFTER_S,
                 stall_after: float = STALL_S, link: WorldLink | None = None) -> None:
        self.simulated = simulated
        self._cond = threading.Condition()
        self._t = 0.0
        self._woken = False
        self._last_tick = time.monotonic()
        self._start_wall = time.monotonic()
        self._err = err
        self.lost_after = lost_after
        self.stall_after = stall_after
        self.stalls = 0  # how many times /clock stopped for longer than stall_after
        self._stalled_since: float | None = None
        self._told_stall = False
        self.link = link  # says the world is out of reach when /clock stops with the network

    def set_time(self, t: float) -> None:
        """A ``/clock`` sample (on a Zenoh thread); time never goes back."""
        with self._cond:
            self._last_tick = time.monotonic()
            if t > self._t:
                self._t = t
            self._cond.notify_all()

    def wake(self) -> None:
        with self._cond:
            self._woken = True
            self._cond.notify_all()

    def now(self) -> float:
        if not self.simulated:
            return time.monotonic() - self._start_wall
        with self._cond:
            return self._t

    def _say(self, text: str) -> None:
        print(f"armsight: {text}", file=self._err or sys.stderr, flush=True)

    def sleep(self, seconds: float) -> None:
        target = self.now() + max(0.0, float(seconds))
        with self._cond:
            while True:
                if self.link is not None:
                    self.link.check()
                if self._woken:
                    self._woken = False
                    return
                if not self.simulated:
                    left = target - self.now()
                    if left <= 0:
                        return
                    self._cond.wait(min(left, 0.1))
                    continue
                if self._t >= target - 1e-9:
                    self._end_stall()
                    return
                silent = time.monotonic() - self._last_tick
                if silent > self.stall_after and self._stalled_since is None:
                    self._stalled_since = self._last_tick
                    self.stalls += 1
                    self._told_stall = self.link is None or not self.link.clock_stalled(silent)
                    if self._told_stall:
                        self._say(f"warning: no /clock from the world's nodes for {silent:.1f} s (the network or "
                                  "armsight bringup is gone?); the arm stops itself; waiting")
                if silent > self.lost_after:
                    raise WorldLost(f"the world's nodes have sent no /clock for {silent:.0f} s: the run ends")
                self._cond.wait(0.1)
                if self._stalled_since is not None and time.monotonic() - self._last_tick < self.stall_after:
                    self._end_stall()

    def _end_stall(self) -> None:
        if self._stalled_since is not None:
            if self._told_stall:
                self._say(f"the world's clock is back after {self._last_tick - self._stalled_since:.1f} s; "
                          "the run goes on")
            self._stalled_since = None
            if self.link is not None:
                self.link.clock_back()


def _bringup_silent(name: str) -> ConfigError:
    return ConfigError(f"{name} did not answer within {INIT_WAIT_S:g} s: is `armsight bringup --transport zenoh` "
                       "running and reachable?", key="--robot", value="remote")


def open_remote_world(options: WorldOptions, err: TextIO | None = None) -> World:
    """Join the network, wait for the world's nodes, follow their clock. The world's transport is the graph's."""
    transport_options: TransportOptions | None = options.transport
    if transport_options is None or not transport_options.zenoh:
        raise ConfigError("--robot remote reaches the arm over the network: add --transport zenoh",
                          key="--transport", value="inprocess")
    if options.camera is not None:
        raise ConfigError("--robot remote uses the remote world's camera; drop --camera", key="--camera",
                          value=options.camera)
    out = err or sys.stderr
    session = open_session(transport_options, wait_link=10.0)
    try:
        from armsight.transport.zenoh.qos import IMAGE_QOS
        from armsight.wire import deserialize, type_hash

        init_node = session.create_node("armsight_remote_init")
        wait_init_finish(init_node, INIT_FINISH, INIT_WAIT_S,
                         lambda text: print(f"armsight: {text}", file=out, flush=True), _bringup_silent)
        init_node.close()
        link = WorldLink(session, err=out)
        clock = RemoteClock(simulated=True, err=out, link=link)
        seen = threading.Event()

        def on_clock() -> None:
            while (got := sub.take()) is not None:
                try:
                    stamp = deserialize(got.payload, CLOCK_TYPE).clock
                except Exception:  # noqa: BLE001 - a bad sample is dropped
                    continue
                clock.set_time(stamp.sec + stamp.nanosec * 1e-9)
                seen.set()

        node = session.create_node("armsight_remote_clock")
        sub = node.create_subscription(CLOCK_TOPIC, CLOCK_TYPE, type_hash(CLOCK_TYPE), IMAGE_QOS, on_clock)
        if not seen.wait(CLOCK_WAIT_S):
            clock.simulated = False  # no /clock: a real arm, wall time
        from armsight.bringup.transport_options import open_transport

        transport = open_transport(transport_options, session)
        transport.add_arrival_listener(clock.wake)
        # The app asks the graph whether an arm is there (a servo_states publisher): by the time it is made,
        # the transport's view of the other processes must have caught up.
        deadline = time.monotonic() + CLOCK_WAIT_S
        while transport.publisher_count(SERVO_STATES) == 0 and time.monotonic() < deadline:
            time.sleep(0.02)
        link.world = heartbeat_name(session, SERVO_STATES) or link.world
        transport.watch_remote_publishers(SERVO_STATES, link.on_change)
    except BaseException:
        session.close()
        raise
    world = World(bus=None, camera=None, clock=clock, camera_info=None, profile=options.profile,  # type: ignore[arg-type]
                  is_sim=clock.simulated, transport=transport, link=link)
    world.on_close.append(session.close)
    print(f"armsight: the world's nodes answered; {'simulated time from /clock' if clock.simulated else 'wall time'}",
          file=out, flush=True)
    return world
