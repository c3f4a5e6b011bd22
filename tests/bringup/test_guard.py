"""The servo controller's guard (armsight bringup): the arm stops when its remote commander goes or falls
silent in the middle of a move, and not otherwise."""

from armsight.bringup.nodes import COMMAND_SILENCE_S, MOVE_GAP_S, ServoControllerNode
from armsight.graph import Graph, InProcessTransport
from armsight.graph import names as N
from armsight.graph.messages import ServosPosition

from .fake_world import fake_world


class WatchedTransport(InProcessTransport):
    """In process, plus a way for the test to say a remote publisher came or went."""

    def __init__(self) -> None:
        super().__init__()
        self.watchers = []

    def watch_remote_publishers(self, topic, on_change):
        self.watchers.append((topic, on_change))


def setup(transport=None):
    world = fake_world()
    g = Graph(world.clock, transport=transport)
    controller = ServoControllerNode(g, world, state_hz=20.0, guard=True)
    pub = g.create_node("app").create_publisher(ServosPosition, N.SERVO_CONTROLLER)
    return world, g, controller, pub


def test_a_long_move_left_without_word_is_stopped_where_the_arm_is():
    world, g, controller, pub = setup()
    pub.publish(ServosPosition.of_pulses(5.0, ((1, 1000),)))
    g.run(until=COMMAND_SILENCE_S - 0.1)
    assert controller.guard_stops == []
    g.run(until=COMMAND_SILENCE_S + 0.2)
    assert len(controller.guard_stops) == 1 and "in the middle of a move" in controller.guard_stops[0]
    stopped_at = world.bus.read_positions([1])[1]
    assert 500 < stopped_at < 1000  # cut short, not finished
    g.run(until=6.0)
    assert world.bus.read_positions([1])[1] == stopped_at  # and it stays there


def test_a_streamed_trajectory_and_an_idle_arm_are_left_alone():
    world, g, controller, pub = setup()
    t = 0.0
    while t < 3.0:  # a 50 Hz trajectory for 3 s: never silent
        pub.publish(ServosPosition.of_pulses(0.02, ((1, 500 + int(100 * t)),)))
        t += 0.02
        g.run(until=t)
    g.run(until=t + 3 * COMMAND_SILENCE_S)  # the move is over: silence is just an idle arm
    assert controller.guard_stops == []
    assert world.bus.read_positions([1])[1] == 500 + int(100 * (t - 0.02))


def test_the_commander_going_away_stops_the_arm_and_the_next_one_moves_it_again():
    transport = WatchedTransport()
    world, g, controller, pub = setup(transport)
    ((topic, on_change),) = transport.watchers
    assert topic == "/servo_controller"
    pub.publish(ServosPosition.of_pulses(2.0, ((1, 900),)))
    g.run(until=0.5)
    on_change("/color_sorting (Zenoh session ab12)", False)
    assert controller.guard_stops == ["the app commanding the arm went away (/color_sorting (Zenoh session ab12))"]
    held = world.bus.read_positions([1])[1]
    g.run(until=2.5)
    assert world.bus.read_positions([1])[1] == held < 900
    pub.publish(ServosPosition.of_pulses(0.5, ((1, 700),)))  # the next app
    g.run(until=3.5)
    assert world.bus.read_positions([1])[1] == 700


def test_an_app_that_leaves_with_the_arm_idle_has_left_and_nothing_is_stopped():
    transport = WatchedTransport()
    world, g, controller, pub = setup(transport)
    logs = []
    g.log_sink = logs.append
    ((_, on_change),) = transport.watchers
    pub.publish(ServosPosition.of_pulses(0.5, ((1, 800),)))
    g.run(until=0.5 + MOVE_GAP_S + 0.5)  # the move is over and the app stood still a while: it finished
    on_change("/color_sorting (Zenoh session ab12)", False)
    g.run(until=g.clock.now() + 0.1)
    assert controller.guard_stops == []
    said = [r.message for r in logs if "/color_sorting (Zenoh session ab12)" in r.message]
    assert said == ["the app commanding the arm left (/color_sorting (Zenoh session ab12)); the arm was idle"]
    assert not any("arm stopped" in r.message for r in logs)
    assert world.bus.read_positions([1])[1] == 800


def test_a_commander_gone_between_two_segments_of_a_trajectory_stops_the_arm():
    transport = WatchedTransport()
    world, g, controller, pub = setup(transport)
    ((_, on_change),) = transport.watchers
    t = 0.0
    while t < 1.0:  # streamed 20 ms segments; the process dies after one ended and before the next
        pub.publish(ServosPosition.of_pulses(0.02, ((1, 500 + int(100 * t)),)))
        t += 0.02
        g.run(until=t)
    g.run(until=t + 0.2)  # the liveliness token's going reaches the world a little later
    on_change("/color_sorting (Zenoh session ab12)", False)
    assert controller.guard_stops == ["the app commanding the arm went away (/color_sorting (Zenoh session ab12))"]
