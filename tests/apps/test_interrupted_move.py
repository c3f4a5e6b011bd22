"""A move a network drop cut short (--robot remote): the app sends it again once the world is back and its
sequence waits for it; a drop while the arm was idle sends nothing; in one process nothing of it exists."""

import pytest

from armsight.apps.base import App, AppContext
from armsight.apps.interrupted_move import AT_GOAL_PULSES, SentMove, resend_duration, servo_seconds
from armsight.bringup.nodes import ServoControllerNode
from armsight.graph import Graph, InProcessTransport
from armsight.robot.profile_registry import get_profile
from tests.bringup.fake_world import RampBus, fake_world

JETARM = get_profile("jetarm")
START = (500, 500, 500, 500, 500)
GOAL = (700, 450, 380, 560, 500)  # servo 1 goes furthest: 200 pulses
RAMP_S = 2.0  # slower than the servos' top speed (200 pulses at 0.24 deg a pulse, 300 deg/s: 0.16 s)


class Link:
    """What the app reads of bringup.world_link.WorldLink: how many drops, and whether the world is reached."""

    def __init__(self) -> None:
        self.drops = 0
        self.out_of_reach = False


class Commanders(InProcessTransport):
    """In process, plus a way to say the app's /servo_controller publisher went (its network dropped)."""

    def __init__(self) -> None:
        super().__init__()
        self.watchers = []

    def watch_remote_publishers(self, topic, on_change):
        self.watchers.append(on_change)


class Sequence(App):
    """A ramp to GOAL (RAMP_S), a wait of ``then`` after it, then the next step: the gripper."""

    def __init__(self, graph: Graph, ctx: AppContext, then: float = 0.0) -> None:
        super().__init__(graph, ctx, "sequence")
        self.then = then
        self.next_step: tuple[float, list[int] | None] | None = None  # when, and where the arm was read back
        self.create_task(self._run(), "run")

    def _run(self):
        yield from self.go_to(GOAL, RAMP_S)
        yield self.then
        self.next_step = (self.get_clock().now(), self.arm_pulses())
        self.move_gripper(0.2, 540)
        yield 0.2


class TrailingBus(RampBus):
    """Servos that trail their ramp by ``lag`` seconds, as the simulator's do (some 0.05 s): at the ramp's end
    the arm is still on its way."""

    def __init__(self, clock, lag: float) -> None:
        super().__init__(clock)
        self.lag = lag

    def _now_pos(self, i: int) -> float:
        if i not in self.ramps:
            return float(self.pos[i])
        t0, p0, t1, p1 = self.ramps[i]
        t = self.clock.now() - self.lag
        if t >= t1:
            return p1
        return p0 if t <= t0 else p0 + (p1 - p0) * (t - t0) / (t1 - t0)


def setup(link: Link | None, then: float = 0.0, lag: float = 0.0):
    world = fake_world()
    if lag:
        world.bus = TrailingBus(world.clock, lag)
    world.bus.pos.update(dict(zip(JETARM.arm_servo_ids, START, strict=True)))
    transport = Commanders()
    g = Graph(world.clock, transport=transport)
    controller = ServoControllerNode(g, world, state_hz=20.0, guard=True)
    app = Sequence(g, AppContext(profile=JETARM, is_sim=False, link=link), then)
    return world, g, controller, app, transport


def drop(world, g, link, transport, at: float, lasting: float = 5.0) -> None:
    """At ``at`` the network drops for ``lasting`` seconds: the world's guard hears that the app's commander
    went, the app's link that the world is out of reach, and, the app's clock following /clock, its time jumps
    by the drop's length when /clock comes again (before the world's nodes are seen back)."""
    g.run(until=at)
    link.drops += 1
    link.out_of_reach = True
    for on_change in transport.watchers:
        on_change("/sequence (Zenoh session 1)", False)
    world.clock._t += lasting


def arm_moves(world, since: int = 0) -> list[tuple[float, float, dict[int, int]]]:
    """The moves the servo bus got (time, duration, arm goals), from the ``since``-th on."""
    arm = set(JETARM.arm_servo_ids)
    return [(t, d, {i: p for i, p in targets if i in arm}) for t, d, targets in world.bus.log[since:]
            if any(i in arm for i, _ in targets)]


def test_a_move_a_drop_cut_short_is_sent_again_and_the_sequence_waits_for_it():
    link = Link()
    world, g, controller, app, transport = setup(link)
    drop(world, g, link, transport, at=0.8)  # 40% of the way
    assert len(controller.guard_stops) == 1  # the world stopped the arm part way
    stopped = world.bus.read_positions(list(JETARM.arm_servo_ids))
    assert 550 < stopped[1] < 650
    sent = len(world.bus.log)
    g.run(until=world.clock.now() + 0.5)  # /clock is back, the world's nodes not yet: nothing is sent
    assert len(world.bus.log) == sent and app.next_step is None
    link.out_of_reach = False
    g.run(until=world.clock.now() + 4.0)
    ((t, duration, goals),) = arm_moves(world, sent)
    assert goals == dict(zip(JETARM.arm_servo_ids, GOAL, strict=True))  # the same goal
    # scaled to what was left (servo 1: from ~600 to 700 of 500 to 700), at most the original, never faster
    # than the servos' top speed
    left = {i: g_ - stopped[i] for i, g_ in goals.items()}
    speed_limit = servo_seconds(stopped, list(goals.items()), JETARM)
    assert speed_limit <= duration <= RAMP_S
    assert duration == pytest.approx(RAMP_S * max(abs(v) for v in left.values()) / 200, abs=0.01)
    # the sequence's next step only once the re-sent ramp has ended, with the arm at the goal
    when, arm = app.next_step
    assert when >= t + duration
    assert all(abs(a - b) <= AT_GOAL_PULSES for a, b in zip(arm, GOAL, strict=True))
    assert [d for _, d, targets in world.bus.log[sent:] if targets == [(10, 540)]] == [0.2]


def test_a_drop_while_the_arm_is_idle_sends_nothing_again():
    link = Link()
    world, g, controller, app, transport = setup(link, then=3.0)
    drop(world, g, link, transport, at=RAMP_S + 1.5)  # the ramp ended 1.5 s before
    assert controller.guard_stops == []  # the world saw an idle arm
    sent = len(world.bus.log)
    link.out_of_reach = False
    back = world.clock.now()
    g.run(until=back + 2.0)
    assert arm_moves(world, sent) == []
    # its wait ran out in the drop: the sequence goes on once a state from after the return has come
    assert app.next_step is not None and back < app.next_step[0] <= back + 0.15


def test_a_drop_that_stopped_an_arm_already_at_its_goal_sends_nothing_again():
    # The ramp's end, as the states tell it, came just before the drop; the world's guard still stops the
    # arm (it allows a gap after a move): nothing is left to go.
    link = Link()
    world, g, controller, app, transport = setup(link, then=0.5)
    drop(world, g, link, transport, at=RAMP_S + 0.2)
    assert len(controller.guard_stops) == 1
    sent = len(world.bus.log)
    link.out_of_reach = False
    g.run(until=world.clock.now() + 2.0)
    assert arm_moves(world, sent) == [] and app.next_step is not None


def test_a_drop_just_after_the_ramps_end_with_the_arm_still_short_of_its_goal_sends_it_again():
    # The states have said the ramp is over, but the servos trail it: the world's guard stops the arm short of
    # its goal (as a starved test's late cut did in the network-drop e2e), and that move is finished too.
    link = Link()
    world, g, controller, app, transport = setup(link, then=0.5, lag=0.4)
    drop(world, g, link, transport, at=RAMP_S + 0.2)
    assert app._last_move.ended and len(controller.guard_stops) == 1
    stopped = world.bus.read_positions(list(JETARM.arm_servo_ids))
    assert 660 < stopped[1] < 700 - AT_GOAL_PULSES
    sent = len(world.bus.log)
    link.out_of_reach = False
    g.run(until=world.clock.now() + 4.0)
    ((t, duration, goals),) = arm_moves(world, sent)
    assert goals == dict(zip(JETARM.arm_servo_ids, GOAL, strict=True))
    when, arm = app.next_step
    assert when >= t + duration
    assert all(abs(a - b) <= AT_GOAL_PULSES for a, b in zip(arm, GOAL, strict=True))


def test_in_one_process_the_tasks_are_the_apps_own():
    world, g, controller, app, _ = setup(None)
    ((task,),) = [[t for t in g.executor._tasks if t.name.endswith(".run")]]
    assert task._gen.gi_code.co_name == "_run"  # not wrapped
    g.run(until=RAMP_S + 0.5)
    assert app._last_move is None and app.next_step is not None


def test_resend_duration_is_the_rest_of_the_ramp_bounded_by_the_original_and_the_speed_limit():
    move = SentMove(((1, 700), (2, 450)), 2.0, start={1: 500, 2: 500})
    assert resend_duration(move, {1: 600, 2: 475}, JETARM) == pytest.approx(1.0)  # half of the way left
    assert resend_duration(move, {1: 500, 2: 500}, JETARM) == pytest.approx(2.0)  # none of it done
    assert resend_duration(move, {1: 450, 2: 500}, JETARM) == pytest.approx(2.0)  # pushed back: at most the ramp
    # a fast ramp, nearly over: never faster than the servos (10 pulses: 2.4 deg at 300 deg/s)
    fast = SentMove(((1, 700),), 0.2, start={1: 500})
    assert resend_duration(fast, {1: 690}, JETARM) == pytest.approx(0.02)
    with_grip = resend_duration(fast, {1: 690, 10: 300}, JETARM, also=((10, 540),))
    assert with_grip >= servo_seconds({10: 300}, [(10, 540)], JETARM) > 0.02
    too_fast = SentMove(((1, 700),), 0.05, start={1: 500})
    assert resend_duration(too_fast, {1: 500}, JETARM) == pytest.approx(servo_seconds({1: 500}, [(1, 700)], JETARM),
                                                                        abs=0.001)
    unknown = SentMove(((1, 700),), 0.8)  # no read-back when it was sent: the whole ramp
    assert resend_duration(unknown, {1: 650}, JETARM) == pytest.approx(0.8)


def test_a_sent_move_ends_once_a_state_has_held_its_goals_for_its_ramp():
    move = SentMove(((1, 700),), 1.0, start={1: 500})
    move.on_state(0.1, {1: 500})
    assert move.since is None
    move.on_state(0.2, {1: 700})
    move.on_state(1.1, {1: 700})
    assert move.since == 0.2 and not move.ended
    move.on_state(1.2, {1: 700})
    assert move.ended and not move.left_to_go({1: 698}) and move.left_to_go({1: 690})
