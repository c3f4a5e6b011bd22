"""Network faults under split deployment (issue 12, item 6), every part its own process: a router on 127.0.0.1
at a free port, ``armsight bringup --sim`` linked to it directly, and ``run color_sorting --robot remote`` as a
Zenoh client whose one link goes through a TCP proxy (tests/support/tcp_proxy.py), so that cutting the proxy
cuts the app off from the world altogether (a peer would keep its direct link to bringup).

Behaviour only: what each side says and does; the waits are generous hang guards for a loaded machine.
"""

from __future__ import annotations

import ast
import json
import re
import threading
import time

import pytest

from armsight.apps.interrupted_move import AT_GOAL_PULSES
from armsight.apps.pick_place import RELEASE_OPEN_PULSE
from armsight.robot.profile_registry import get_profile
from armsight.transport.zenoh.qos import QoSProfile
from armsight.wire import deserialize, type_hash
from tests.support.tcp_proxy import TcpProxy

from .test_split_deployment_e2e import WAIT_S, Proc, Router, bringup, clock_follower, events

pytestmark = pytest.mark.e2e

DROP_S = 5.0
STATES = "servo_controller_msgs/msg/ServoStateList"
ARM = get_profile("jetarm").arm_servo_ids
GRIPPER = get_profile("jetarm").gripper.servo_id
OPEN_MAX = RELEASE_OPEN_PULSE  # the gripper's goal at most this: the fingers are open
MID_MOVE_PULSES = 60  # the drop comes part way through a move of at least this many pulses (15 degrees)
# The world's log gives the stop's time to the millisecond, and a state stamped at that very instant may have
# been published before the stop or after it (the same tick of its executor; and a stamp read back as
# sec + nanosec * 1e-9 can fall either side of the logged value: 1.6099999999999999 for 1.610): such a state
# belongs to neither side.
STOP_INSTANT_S = 0.0005
# The app's word when it sends the move a drop cut short again: when (its clock) and the goals.
RESENT = re.compile(r"\[WARN\] \[([0-9.]+)\] \[color_sorting\]: the world is back after a network drop: the move "
                    r"it cut short is sent again, goals (\{[^}]*\})")


@pytest.fixture
def router():
    r = Router()
    yield r
    r.proc.stop()


class StateLog:
    """Every servo state the world publishes, as (stamp, positions) and (stamp, goals by id), read in a thread
    of the test (its own subscription, deep enough to miss none of the 100 a second)."""

    def __init__(self, session) -> None:
        self.sub = session.create_node("test_states").create_subscription(
            "/controller_manager/servo_states", STATES, type_hash(STATES), QoSProfile(depth=2000))
        self.states: list[tuple[float, tuple[int, ...]]] = []
        self.full: list[tuple[float, dict[int, int], dict[int, int]]] = []  # (stamp, goals, positions)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            while (got := self.sub.take()) is not None:
                msg = deserialize(got.payload, STATES)
                stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                self.states.append((stamp, tuple(s.position for s in msg.servo_state)))
                self.full.append((stamp, {s.id: s.goal for s in msg.servo_state},
                                  {s.id: s.position for s in msg.servo_state}))
            time.sleep(0.002)

    def between(self, t0: float, t1: float) -> list[tuple[int, ...]]:
        return [p for t, p in list(self.states) if t0 <= t <= t1]

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)


def spread(positions: list[tuple[int, ...]]) -> int:
    """The most any servo moved over these states, in pulses."""
    return max(max(col) - min(col) for col in zip(*positions, strict=True))


def mid_move(log: StateLog) -> None:
    """Wait until the world's latest servo state shows the arm part way through a move with the fingers open
    (not carrying: a block held through the stop could slip out): some servo between a quarter and three
    quarters of its way, a way of MID_MOVE_PULSES or more, from where it was when the move's goals came."""
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        states = list(log.full)
        if states:
            _, goals, positions = states[-1]
            k = len(states) - 1
            while k > 0 and states[k - 1][1] == goals:
                k -= 1
            start = states[k][2]  # the first state that carried these goals
            if goals[GRIPPER] <= OPEN_MAX:
                for i in ARM:
                    way, left = abs(goals[i] - start[i]), abs(goals[i] - positions[i])
                    if way >= MID_MOVE_PULSES and way / 4 <= left <= 3 * way / 4:
                        return
        time.sleep(0.002)
    raise AssertionError("the arm never was part way through a move")


def stop_view(log: StateLog, stopped_at: float) -> tuple[dict[int, int], dict[int, int]]:
    """What the world's stop left: the goals its last state before the stop held, and where the arm came to
    rest after it (the last state in the second after it; the app was cut off all that time). The rest, not
    the last state before the stop: the servos coast a few pulses on after a stop, and where they come to rest
    is what the app reads when the world is back."""
    before = [(t, g) for t, g, _ in log.full if t < stopped_at - STOP_INSTANT_S]
    after = [(t, p) for t, _, p in log.full if stopped_at + STOP_INSTANT_S < t <= stopped_at + 1.0]
    return max(before, key=lambda s: s[0])[1], max(after, key=lambda s: s[0])[1]


def left_to_go(goals: dict[int, int], settled: dict[int, int], among=ARM) -> bool:
    """Some servo (of ``among``) came to rest more than AT_GOAL_PULSES from its goal."""
    return any(abs(goals[i] - settled[i]) > AT_GOAL_PULSES for i in goals if i in among)


def held_before(log: StateLog, stopped_at: float, goals: dict[int, int]) -> bool:
    """Some state before the stop carried ``goals``: the world had taken that command."""
    return any(all(g.get(i) == v for i, v in goals.items()) for t, g, _ in list(log.full)
               if t < stopped_at - STOP_INSTANT_S)


def finished_before_the_next_step(log: StateLog, stopped_at: float, goals: dict[int, int]) -> bool:
    """After the stop, the world took ``goals`` (the move sent again) and, before it took any other command
    (the sequence's next step), read the arm back at them."""
    after = [(g, p) for t, g, p in sorted(log.full, key=lambda s: s[0]) if t > stopped_at + STOP_INSTANT_S]
    start = next(k for k, (g, _) in enumerate(after) if all(g[i] == v for i, v in goals.items()))
    held = after[start][0]
    for g, p in after[start:]:
        if g != held:
            return False  # the next command came first
        if all(abs(p[i] - goals[i]) <= AT_GOAL_PULSES for i in goals if i in ARM):
            return True
    return False


def test_a_5_s_network_drop_mid_move_stops_the_arm_and_the_sort_resumes_and_finishes(router, tmp_path):
    world = bringup(router, 2, "--verbose")  # INFO too: the guard's word if the arm was between moves
    proxy = TcpProxy(router.port)
    session, _clock, _states = clock_follower(router)
    log = StateLog(session)
    try:
        app = Proc("run", "color_sorting", "--robot", "remote", "--transport", "zenoh", "--zenoh-mode", "client",
                   "--connect", proxy.endpoint, "--json", "--out", str(tmp_path / "out"))
        try:
            app.wait_for(r'"event": "pick"')  # the arm is about to go to the first block
            mid_move(log)  # ... and the world's states show it part way through a move
            proxy.cut(DROP_S)
            # The world's side: its servo controller stopped the arm where it was (or, had the cut come between
            # two moves of the pick, saw the arm idle as its commander went).
            stop = world.wait_for(r"\[([0-9.]+)\] \[controller_manager\]: (arm stopped at t=[0-9.]+: (the app "
                                  r"commanding the arm went away|nothing commanded for)|the app commanding the arm "
                                  r"left)", "err", timeout=60)
            stopped_at = float(stop.group(1))
            # The app's side: one line that says it lost the world, and which.
            lost = app.wait_for(r"armsight: warning: lost the world's nodes \((/controller_manager[^)]*\))\)",
                                "err", timeout=60)
            assert "Zenoh session" in lost.group(1), app.text()
            app.wait_for(r"armsight: the world's nodes are back after", "err", timeout=60)
            # Still, measured on the world's side: the servo states in the second after the stop (the app was
            # cut off all that time) read the same pulses, give or take the servos settling.
            still = log.between(stopped_at + 0.1, stopped_at + 1.0)
            assert len(still) >= 2 and spread(still) <= 3, (still, world.text())
            app.wait_for(r'"summary"', timeout=WAIT_S)
            rc = app.finish()
        finally:
            app.stop()
        assert rc == 0, app.text()
        err = "".join(app.err)
        # The drop is said once, as the world lost, then back; not also as /clock stopping. All the app said of
        # the world's reach, in order: before the drop a loaded machine may have held up /clock long enough to
        # be told (STALL_S of wall time: bringup, the app or this process's proxy starved), and its coming back
        # told too; such a pause, over before the drop began, is not the drop.
        kinds = {"armsight: warning: no /clock": "paused", "armsight: the world's clock is back": "resumed",
                 "armsight: warning: lost the world's nodes": "lost", "armsight: the world's nodes are back": "back"}
        said = [kind for ln in app.err for start, kind in kinds.items() if ln.startswith(start)]
        drop = said.index("lost")
        assert said[drop:] == ["lost", "back"], err
        assert said[:drop] == ["paused", "resumed"] * (drop // 2), err
        assert proxy.cuts == 1 and proxy.refused >= 1  # the app did try to come back while it was down
        # A move the drop cut short is sent again, once, the same goals, and it ends with the arm there before
        # the sequence's next step; a drop between moves (the world saw the arm idle, or at its goals) sends
        # nothing again.
        resent = [m for ln in app.err if (m := RESENT.search(ln))]
        assert len(resent) <= 1, err
        held, settled = stop_view(log, stopped_at)
        if stop.group(3) is not None and left_to_go(held, settled):
            assert resent, err  # the stop left the arm short of the goals the world held: that move is finished
        if resent:
            goals = ast.literal_eval(resent[0].group(2))
            # The move the world held at the stop, whole; or a command the cut lost on its way, that no state
            # before the stop carried (the app's last, sent just as the link went).
            assert (set(ARM) <= set(goals) and all(held[i] == v for i, v in goals.items())
                    or not held_before(log, stopped_at, goals)), (goals, held, err)
            assert left_to_go(goals, settled, among=goals), (goals, settled, err)  # there was something to finish
            assert finished_before_the_next_step(log, stopped_at, goals), (goals, err)
        # The sort went on after the drop and finished: no block to sort left on the work area (``left`` counts
        # skipped ones too), every block it numbered placed or skipped. (A pick cut short by the drop fails and
        # is tried again as the same block; only a block the stopped arm knocked off the work area could end
        # skipped, as lost, with nothing left.)
        summary = json.loads((tmp_path / "out" / "summary.json").read_text())
        (done,) = events(app, "done")
        assert summary["ended"] == "done" and done["left"] == [], (summary, app.text())
        assert summary["placed"] == summary["blocks"] >= 9, (summary, app.text())
        assert [e for e in events(app, "placed") if e["t"] > stopped_at], app.text()
        assert world.proc.poll() is None  # bringup carries on for the next app
    finally:
        log.close()
        session.close()
        proxy.close()
        world.stop()
