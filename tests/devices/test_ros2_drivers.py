"""The ROS 2 drivers' devices without a network: topic pairing, camera_info, and how faults are judged."""

from __future__ import annotations

import numpy as np
import pytest

from armsight.devices import ros2_drivers as R
from armsight.errors import DeviceError
from armsight.geometry.camera_model import CameraModel
from armsight.transport.zenoh.liveliness import EndpointInfo, EntityKind, NodeInfo
from armsight.transport.zenoh.qos import RELIABLE_QOS
from armsight.wire import deserialize, serialize, type_hash
from armsight.wire.msgs.sensor_msgs import CameraInfo
from armsight.wire.msgs.std_msgs import Header

OTHER_ZID = "abb14af08c7f5036a4ee24b313921ec9"


class FakeSession:
    zid = "1234"

    def __init__(self) -> None:
        self.router = True
        self.router_id = "r"
        self.peer = True
        self.on_change = None

    def routers(self):
        return [self.router_id] if self.router else []

    def peers(self):
        return ["p"] if self.peer else []

    def watch_graph(self, on_change):
        self.on_change = on_change
        return type("Watcher", (), {"close": lambda self: None})()


def servo_subscription() -> EndpointInfo:
    node = NodeInfo(0, OTHER_ZID, 0, "controller_manager")
    return EndpointInfo(node, 3, EntityKind.SUBSCRIPTION, R.SERVO_TOPIC, R.SERVOS_TYPE, type_hash(R.SERVOS_TYPE),
                        RELIABLE_QOS)


class Clock:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def link():
    clock = Clock()
    said: list[str] = []
    session = FakeSession()
    link = R.DriverLink(session, said.append, quiet_s=1.0, give_up_s=5.0, clock=clock)
    return link, session, clock, said


def test_camera_info_is_the_image_topics_sibling():
    assert R.camera_info_topic("/depth_cam/rgb/image_raw") == "/depth_cam/rgb/camera_info"
    assert R.camera_info_topic("/usb_cam/image_rect") == "/usb_cam/camera_info"


def test_a_camera_info_message_becomes_the_camera_it_describes():
    k = np.array([521.9, 0, 339.7, 0, 525.1, 240.3, 0, 0, 1.0])
    msg = CameraInfo(Header(frame_id="usb_cam"), 480, 640, "plumb_bob", np.array([-0.47, 0.18, 0.005, -0.009, 0.0]),
                     k, np.eye(3).reshape(-1), np.zeros(12))
    model = R.camera_model_from_msg(deserialize(serialize(msg), R.INFO_TYPE))
    assert isinstance(model, CameraModel)
    assert np.allclose(model.K, k.reshape(3, 3)) and np.allclose(model.D, msg.d)
    assert (model.width, model.height, model.frame_id) == (640, 480, "usb_cam")


def test_quiet_servo_states_are_said_once_then_back(link):
    link, _, clock, said = link
    link.stream(R.STATES_TOPIC, "the servo controller's read-back")
    clock.t += 0.5
    link.check()
    assert said == [] and not link.quiet(R.STATES_TOPIC)
    clock.t += 1.0
    link.check()
    link.check()
    assert len(said) == 1 and said[0].startswith("warning: nothing on /controller_manager/servo_states for 1.5 s")
    assert link.quiet(R.STATES_TOPIC)
    link._streams[R.STATES_TOPIC].arrived(clock.t)
    link.check()
    assert said[1] == "/controller_manager/servo_states is back after 1.5 s; going on"
    assert not link.quiet(R.STATES_TOPIC)


def test_servo_states_that_stay_away_end_the_run(link):
    link, _, clock, _ = link
    link.stream(R.STATES_TOPIC, "the servo controller's read-back")
    clock.t += 1.5
    link.check()
    clock.t += 5.1
    with pytest.raises(DeviceError, match="did not come back"):
        link.check()
    with pytest.raises(DeviceError):  # and from then on, every call
        link.check()


def test_quiet_images_end_the_run_only_when_a_frame_is_needed(link):
    link, _, clock, said = link
    link.stream(R.IMAGE_TOPIC, "the camera driver", waits=False)
    clock.t += 30.0  # far past give_up_s: still only said, the app has not asked for a frame
    link.check()
    link.check()
    assert len(said) == 1 and "the run ends if the app needs a frame" in said[0]
    with pytest.raises(DeviceError, match="the app needs a frame and nothing came on /depth_cam/rgb/image_raw"):
        link.needed(R.IMAGE_TOPIC)


def test_a_camera_starved_for_a_moment_is_said_but_a_frame_needed_then_does_not_end_the_run(link):
    link, _, clock, said = link
    link.stream(R.IMAGE_TOPIC, "the camera driver", waits=False)
    clock.t += R.QUIET_S + 0.5
    link.check()
    assert len(said) == 1
    link.needed(R.IMAGE_TOPIC)  # quiet, not yet stopped
    clock.t += R.NEEDED_QUIET_S
    with pytest.raises(DeviceError, match="the app needs a frame"):
        link.needed(R.IMAGE_TOPIC)


def test_a_driver_whose_tokens_go_while_the_router_is_there_has_ended(link):
    link, session, clock, _ = link
    link.watch(R.SERVO_TOPIC, EntityKind.SUBSCRIPTION, "servo controller")
    info = servo_subscription()
    session.on_change(info, True)
    assert link.present(R.SERVO_TOPIC, EntityKind.SUBSCRIPTION)
    session.on_change(info, False)
    link.check()  # judged only once it has settled
    clock.t += R.GONE_SETTLE_S + 0.01
    with pytest.raises(DeviceError, match="servo controller went away"):
        link.check()


def test_tokens_lost_with_the_network_are_waited_for_and_may_come_back(link):
    link, session, clock, said = link
    link.watch(R.SERVO_TOPIC, EntityKind.SUBSCRIPTION, "servo controller")
    info = servo_subscription()
    session.on_change(info, True)
    session.router = session.peer = False
    session.on_change(info, False)
    clock.t += 1.0
    link.check()
    assert said == ["warning: lost the Zenoh router and every peer; waiting for them"]
    session.router = session.peer = True
    session.on_change(info, True)
    clock.t += 1.0
    link.check()
    assert said[-1] == "the Zenoh router is back" and link.failure is None


def test_a_router_that_restarted_between_two_looks_is_said_lost_and_back(link):
    link, session, clock, said = link
    clock.t += 1.0
    link.check()
    assert said == []
    session.router_id = "r2"  # gone and back again (a new Zenoh id) before the app looked
    clock.t += 1.0
    link.check()
    assert said == ["warning: lost the Zenoh router; the drivers are still reached directly, going on",
                    "the Zenoh router is back"]


def test_own_tokens_are_not_the_drivers(link):
    link, session, clock, _ = link
    link.watch(R.SERVO_TOPIC, EntityKind.SUBSCRIPTION, "servo controller")
    own = servo_subscription()
    own = EndpointInfo(NodeInfo(0, "1234", 0, "armsight_world"), 1, own.kind, own.name, own.ros_type,
                       own.type_hash, own.qos)
    session.on_change(own, True)
    assert not link.present(R.SERVO_TOPIC, EntityKind.SUBSCRIPTION)


class FakeSubscription:
    def __init__(self) -> None:
        self.items: list = []

    def take(self):
        return self.items.pop(0) if self.items else None

    def close(self) -> None:
        pass


class FakeNode:
    def __init__(self) -> None:
        self.subs: dict[str, FakeSubscription] = {}

    def create_subscription(self, topic, *_args):
        self.subs[topic] = FakeSubscription()
        return self.subs[topic]


def arrived(msg, received_ns: int):
    from armsight.transport.zenoh.session import ReceivedMessage

    return ReceivedMessage(bytes(serialize(msg)), None, "", received_ns)


def test_the_camera_gives_new_frames_once_in_bgr_and_never_stale_ones(link, monkeypatch):
    import time

    monkeypatch.setattr(R, "MAX_FRAME_AGE_S", 30.0)  # a loaded machine may pause the test for a while

    from armsight.wire.image import image_from_array
    from armsight.wire.msgs.builtin_interfaces import Time

    link, *_ = link
    node = FakeNode()
    camera = R.Ros2Camera(node, link, R.IMAGE_TOPIC)
    info = CameraInfo(Header(frame_id="depth_cam_rgb_frame"), 480, 640, "plumb_bob", np.zeros(5),
                      np.array([450.0, 0, 320, 0, 450, 240, 0, 0, 1]), np.eye(3).reshape(-1), np.zeros(12))
    node.subs[camera.info_topic].items.append(arrived(info, time.time_ns()))
    rgb = np.zeros((480, 640, 3), np.uint8)
    rgb[..., 0] = 200  # red, in RGB order
    now_ns = time.time_ns()
    sent = Time.from_nanoseconds(now_ns - 5_000_000)  # 5 ms before it arrived
    node.subs[R.IMAGE_TOPIC].items.append(arrived(image_from_array(rgb, "rgb8", sent), now_ns))
    frame = camera.read()
    assert frame is not None and frame.image.flags.writeable
    assert frame.image[0, 0].tolist() == [0, 0, 200]  # BGR
    assert frame.info.K[0, 0] == 450.0 and frame.info.width == 640
    # the driver's stamp, moved onto the monotonic clock (the two clocks' offset is steady; 10 ms is slack for
    # the instant between reading the two)
    offset = time.monotonic() - time.time()
    assert abs(frame.stamp - (sent.to_seconds() + offset)) < 0.01
    assert camera.read() is frame  # nothing new: the same frame again, nothing for the camera node to publish
    # a frame that waited longer than MAX_FRAME_AGE_S shows the past: never handed over
    old_ns = time.time_ns() - int(2 * R.MAX_FRAME_AGE_S * 1e9)
    node.subs[R.IMAGE_TOPIC].items.append(arrived(image_from_array(rgb, "rgb8", Time.from_nanoseconds(old_ns)),
                                                  old_ns))
    assert camera.read() is frame
    # a sender whose clock is not this machine's: the arrival time stands in for its stamp
    skewed = Time.from_nanoseconds(time.time_ns() - 3600 * 10**9)
    at_ns = time.time_ns()
    node.subs[R.IMAGE_TOPIC].items.append(arrived(image_from_array(rgb, "rgb8", skewed), at_ns))
    newer = camera.read()
    assert newer is not frame and abs(newer.stamp - (at_ns / 1e9 + offset)) < 0.01


class FakePublisher:
    def __init__(self) -> None:
        self.sent: list = []

    def publish(self, payload) -> None:
        self.sent.append(deserialize(payload, R.SERVOS_TYPE))

    def close(self) -> None:
        pass


class FakeArmNode(FakeNode):
    def create_publisher(self, *_args):
        self.pub = FakePublisher()
        return self.pub


def test_the_bus_publishes_pulses_holds_moves_while_the_states_are_quiet_and_stops_where_the_arm_is(link):
    from armsight.wire.msgs.servo_controller_msgs import ServoState, ServoStateList

    link, _, clock, said = link
    node = FakeArmNode()
    bus = R.Ros2ServoBus(node, link, (1, 10))
    states = ServoStateList(Header(), [ServoState(1, 500, 480, 20, 12000), ServoState(10, 200, 200, 0, 12000)])
    node.subs[R.STATES_TOPIC].items.append(arrived(states, 0))
    assert bus.poll() and bus.read_positions([1, 10]) == {1: 480, 10: 200}
    bus.move(1.5, [(1, 600), (10, 540)])
    (msg,) = node.pub.sent
    assert (msg.duration, msg.position_unit) == (1.5, "pulse")
    assert [(p.id, p.position) for p in msg.position] == [(1, 600.0), (10, 540.0)]
    clock.t += 1.5  # no state since: the arm's state is unknown, so nothing is sent
    bus.move(1.0, [(1, 700)])
    assert len(node.pub.sent) == 1 and bus.held == 1 and said[-1].startswith("warning: nothing on "
                                                                              "/controller_manager/servo_states")
    bus.stop()
    stop = node.pub.sent[-1]
    assert stop.duration == R.STOP_DURATION_S and [(p.id, p.position) for p in stop.position] == [(1, 480.0),
                                                                                                 (10, 200.0)]
