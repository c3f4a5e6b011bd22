import math

import numpy as np
import pytest

from armsight.apps.base import App, AppContext, AppSpec
from armsight.bringup.launch import RunOptions, run_app
from armsight.bringup.nodes import CameraNode, ServoControllerNode
from armsight.graph import Graph
from armsight.graph import names as N
from armsight.graph.messages import (
    CameraInfo,
    Image,
    JointState,
    ServosPosition,
    ServoStateList,
    camera_model,
    image_array,
)
from armsight.robot.profile_registry import get_profile

from .fake_world import INFO, fake_world


def test_the_servo_controller_publishes_servo_and_joint_states_at_its_rate():
    world = fake_world()
    g = Graph(world.clock)
    ServoControllerNode(g, world, state_hz=20.0)
    watcher = g.create_node("watcher")
    states, joints = [], []
    watcher.create_subscription(ServoStateList, N.SERVO_STATES, states.append)
    watcher.create_subscription(JointState, N.JOINT_STATES, joints.append)
    watcher.create_publisher(ServosPosition, N.SERVO_CONTROLLER).publish(ServosPosition.of_pulses(0.5, [(1, 600)]))
    g.run(until=1.0)
    assert len(states) == 20 and len(joints) == 20
    assert [round(s.header.stamp_s, 6) for s in states[:3]] == [0.05, 0.1, 0.15]
    last = states[-1]
    by_id = {s.id: s for s in last.servo_state}
    assert sorted(by_id) == [1, 2, 3, 4, 5, 10]
    assert by_id[1].goal == 600 and by_id[1].position == 600 and by_id[1].error == 0
    # Half way through the ramp the servo lags its goal.
    mid = {s.id: s for s in states[4].servo_state}[1]
    assert mid.goal == 600 and 500 < mid.position < 600 and mid.error == 600 - mid.position
    j = joints[-1]
    assert j.name[:5] == [jt.name for jt in world.profile.joints] and j.name[5] == "gripper"
    assert j.position[0] == pytest.approx(math.radians(world.profile.joint(1).angle_deg(600)))


def test_an_app_has_the_arms_state_before_its_first_move():
    world = fake_world()
    seen = {}

    class Probe(App):
        def start(self):
            self.create_task(self._first(), "first")

        def _first(self):
            seen["pulses"] = self.arm_pulses()
            seen["has_arm"] = self.has_arm()
            seen["t"] = self.get_clock().now()
            yield 0.0

    spec = AppSpec("probe", "probe", lambda g, ctx, s: Probe(g, ctx, "probe"))
    run_app(spec, None, world, RunOptions(duration=0.2, quiet=True))
    assert seen == {"pulses": [500, 500, 500, 500, 500], "has_arm": True, "t": 0.0}


def test_without_an_arm_an_app_knows_it():
    world = fake_world(arm=False)
    seen = {}

    class Probe(App):
        def start(self):
            seen["has_arm"] = self.has_arm()
            seen["pulses"] = self.arm_pulses()

    spec = AppSpec("probe", "probe", lambda g, ctx, s: Probe(g, ctx, "probe"))
    run_app(spec, None, world, RunOptions(duration=0.1, quiet=True, has_arm=False))
    assert seen == {"has_arm": False, "pulses": None}


def test_app_events_are_bounded_with_exact_counts():
    from armsight.apps import base

    g = Graph()
    app = App(g, AppContext(profile=get_profile("jetarm")), "a")
    n = base.EVENTS_KEEP + 250
    for i in range(n):
        app.report("x", event="tick" if i % 2 else "tock")
    assert len(app.events) == base.EVENTS_KEEP and app.events[-1]["event"] == ("tick" if (n - 1) % 2 else "tock")
    assert app.summary()["events"] == n
    assert app.event_counts["tick"] + app.event_counts["tock"] == n


def test_the_camera_hands_subscribers_its_frame_itself():
    world = fake_world()
    g = Graph(world.clock)
    CameraNode(g, world)
    watcher = g.create_node("watcher")
    images, infos = [], []
    watcher.create_subscription(Image, N.IMAGE_RAW, images.append)
    watcher.create_subscription(CameraInfo, N.CAMERA_INFO, infos.append)
    g.run(until=0.1)
    assert len(images) == len(infos) == 3
    assert all(image_array(m) is world.camera.image for m in images)  # no copy in one process
    assert [m.header.stamp.to_nanoseconds() for m in images] == [33_333_333, 66_666_667, 100_000_000]
    assert infos[0].k is infos[2].k  # one model: its arrays built once
    model = camera_model(infos[2])
    assert np.array_equal(model.K, INFO.K) and (model.width, model.height) == (640, 480)


def test_a_move_in_another_unit_is_refused():
    world = fake_world()
    g = Graph(world.clock)
    ServoControllerNode(g, world, state_hz=20.0)
    pub = g.create_node("app").create_publisher(ServosPosition, N.SERVO_CONTROLLER)
    move = ServosPosition.of_pulses(0.5, [(1, 600)])
    move.position_unit = "deg"
    pub.publish(move)
    g.run(until=0.1)
    assert world.bus.log == []
    assert any("ignored a move in 'deg'" in r.message for r in g.log)
