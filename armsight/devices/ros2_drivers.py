"""The vendor's own ROS 2 driver nodes as armsight's camera source and servo bus, over rmw_zenoh.

A JetArm whose ROS 2 runs ``rmw_zenoh_cpp`` has a camera driver publishing ``/depth_cam/rgb/image_raw`` and
``/depth_cam/rgb/camera_info`` and a servo controller (node ``controller_manager``) that takes
``servo_controller_msgs/msg/ServosPosition`` on ``/servo_controller`` and publishes what the servos read back on
``/controller_manager/servo_states``. :class:`Ros2Camera` and :class:`Ros2ServoBus` speak to them through one
:class:`~armsight.transport.zenoh.session.ZenohSession`, below armsight's graph: the app's own graph runs in
this process as with any other world, only the devices are elsewhere.

Faults (:class:`DriverLink`), each said in one line:

- the servo states go quiet (none for ``QUIET_S``): no move is sent while they are (the arm's state is
  unknown); they are waited for ``GIVE_UP_S``, and when they come back the run goes on, else
  :class:`DeviceError` ends it;
- the images go quiet for ``QUIET_S``: said; if they come back before the app next reads the camera, the
  run goes on (a pick under way needs no frames), else that read ends the run (DeviceError). An app cannot
  tell "no frame" from "an empty table" (the sorting app would call itself done), so it is not left to decide
  on nothing; a frame older than ``MAX_FRAME_AGE_S`` is never handed to it either;
- a driver whose liveliness tokens leave the graph while this session still reaches the network was ended
  (killed, or stopped): the run ends at once, nothing more is commanded;
- the router goes (and comes back): said; peers keep their direct links, so the run goes on.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from armsight.errors import DeviceError
from armsight.geometry.camera_model import CameraModel
from armsight.transport.zenoh.liveliness import EndpointInfo, EntityKind, NodeInfo
from armsight.transport.zenoh.qos import IMAGE_QOS, RELIABLE_QOS
from armsight.vision.frame import Frame
from armsight.wire import deserialize, serialize, type_hash
from armsight.wire.image import image_array
from armsight.wire.msgs.sensor_msgs import CameraInfo
from armsight.wire.msgs.servo_controller_msgs import ServoPosition, ServosPosition

IMAGE_TOPIC = "/depth_cam/rgb/image_raw"
SERVO_TOPIC = "/servo_controller"
STATES_TOPIC = "/controller_manager/servo_states"
CONTROLLER_INIT = "/controller_manager/init_finish"
IMAGE_TYPE = "sensor_msgs/msg/Image"
INFO_TYPE = "sensor_msgs/msg/CameraInfo"
SERVOS_TYPE = "servo_controller_msgs/msg/ServosPosition"
STATES_TYPE = "servo_controller_msgs/msg/ServoStateList"
TRIGGER_TYPE = "std_srvs/srv/Trigger"

QUIET_S = 1.0  # a 30 Hz camera or a 20 Hz state that says nothing this long has stopped
GIVE_UP_S = 10.0  # a stopped stream not back within this long ends the run
# The app asking for a frame ends the run once the camera has been quiet this long: a loaded machine can
# starve a 30 Hz driver for a second or two, which is said (QUIET_S) but is no stopped camera.
NEEDED_QUIET_S = 3.0
GONE_SETTLE_S = 0.3  # a token loss is judged this long after it (a router's restart also drops tokens)
STOP_DURATION_S = 0.02  # the bus servos' shortest move: "stay where you are"
ROUTER_CHECK_S = 0.2
MAX_FRAME_AGE_S = 0.25  # a frame that waited longer (while nobody read) shows the past, not the table now
CLOCK_SKEW_S = 1.0  # a header stamp further than this from the arrival is another machine's unsynced clock


def camera_info_topic(image_topic: str) -> str:
    """The camera_info beside an image topic, as image_transport pairs them: ``.../image_raw`` ->
    ``.../camera_info``."""
    parent = image_topic.rsplit("/", 1)[0]
    return f"{parent}/camera_info"


def camera_model_from_msg(msg: CameraInfo) -> CameraModel:
    """The camera a ``sensor_msgs/msg/CameraInfo`` describes (K, D, size, frame)."""
    K = np.asarray(msg.k, dtype=float).reshape(3, 3)
    D = np.asarray(msg.d, dtype=float).reshape(-1)
    return CameraModel(K=K, D=D, width=int(msg.width), height=int(msg.height),
                       frame_id=msg.header.frame_id or "depth_cam_rgb_frame")


def _say(text: str) -> None:
    print(f"armsight: {text}", file=sys.stderr, flush=True)


@dataclass
class _Stream:
    """When a topic last delivered, whether it is said to have stopped, and whether waiting for it is of use."""

    what: str
    last: float
    waits: bool = True
    quiet_since: float | None = None

    def arrived(self, now: float) -> None:
        self.last = now


class DriverLink:
    """The session's view of the vendor's nodes: which streams flow, whether their processes still exist.

    ``check`` is called from the app's thread (the world's reads and moves); it says each change in one
    line and raises :class:`DeviceError` when the run must end. The liveliness watch runs on Zenoh's threads
    and only records.
    """

    def __init__(self, session, say: Callable[[str], None] = _say, quiet_s: float = QUIET_S,
                 give_up_s: float = GIVE_UP_S, clock: Callable[[], float] = time.monotonic) -> None:
        self.session = session
        self.clock = clock
        self.say = say
        self.quiet_s = quiet_s
        self.give_up_s = give_up_s
        self._streams: dict[str, _Stream] = {}
        self._lock = threading.Lock()
        self._watched: dict[tuple[str, EntityKind], str] = {}  # (name, kind) -> what it is, for the message
        self._present: dict[tuple[str, EntityKind], set[str]] = {}  # token keys of other sessions
        self._lost_at: dict[tuple[str, EntityKind], float] = {}
        self.failure: str | None = None
        self._routers = set(session.routers())  # the routers' Zenoh ids, as last looked at
        self._router_checked = 0.0
        self._watcher = session.watch_graph(self._on_change)

    def stream(self, topic: str, what: str, waits: bool = True) -> _Stream:
        """Watch ``topic``; when it goes quiet, wait for it (``waits``) or end the run."""
        s = _Stream(what, self.clock(), waits)
        self._streams[topic] = s
        return s

    def watch(self, name: str, kind: EntityKind, what: str) -> None:
        """Treat ``name``'s ``kind`` endpoint (of another process) leaving the graph as its driver ending."""
        with self._lock:
            self._watched[(name, kind)] = what
            self._present.setdefault((name, kind), set())

    def present(self, name: str, kind: EntityKind) -> bool:
        with self._lock:
            return bool(self._present.get((name, kind)))

    def _on_change(self, info: NodeInfo | EndpointInfo, alive: bool) -> None:
        if not isinstance(info, EndpointInfo) or info.node.zid == self.session.zid:
            return
        key = (info.name, info.kind)
        with self._lock:
            if key not in self._present:
                return
            tokens = self._present[key]
            token = info.token_key()
            if alive:
                tokens.add(token)
                self._lost_at.pop(key, None)
            else:
                tokens.discard(token)
                if not tokens:
                    self._lost_at[key] = self.clock()

    def _linked(self) -> bool:
        return bool(self.session.routers() or self.session.peers())

    def _check_router(self, now: float) -> None:
        """Say when the router goes and comes back (peers keep their direct links meanwhile).

        Looked at every ``ROUTER_CHECK_S`` at most, and only when the app reads or moves, so a router that
        restarts quickly may be back before a look sees it gone: a restarted router has a new Zenoh id,
        and a router id that went is a router lost, whatever is there now."""
        if now < self._router_checked + ROUTER_CHECK_S:
            return
        self._router_checked = now
        routers = set(self.session.routers())
        if routers == self._routers:
            return
        gone, came = self._routers - routers, routers - self._routers
        self._routers = routers
        if gone:
            if self.session.peers():
                self.say("warning: lost the Zenoh router; the drivers are still reached directly, going on")
            else:
                self.say("warning: lost the Zenoh router and every peer; waiting for them")
        if came:
            self.say("the Zenoh router is back")

    def check(self) -> None:
        """Say what changed; raise DeviceError when a driver has ended or a stream stayed away too long."""
        if self.failure is not None:
            raise DeviceError(self.failure)
        now = self.clock()
        self._check_router(now)
        with self._lock:
            lost = [(k, t) for k, t in self._lost_at.items() if now - t >= GONE_SETTLE_S]
        for (name, _kind), _t in lost:
            if self._linked():
                what = self._watched[(name, _kind)]
                self._fail(f"the vendor's {what} went away ({name} left the ROS 2 graph while the network "
                           "is up): its process ended; nothing more is commanded")
        for topic, s in self._streams.items():
            silent = now - s.last
            if s.quiet_since is None and silent > self.quiet_s:
                s.quiet_since = s.last
                why = "" if self._linked() else " (no Zenoh router or peer is reachable)"
                if not s.waits:
                    self.say(f"warning: nothing on {topic} for {silent:.1f} s{why}: {s.what} stopped; the run "
                             "ends if the app needs a frame before it is back")
                    continue
                self.say(f"warning: nothing on {topic} for {silent:.1f} s{why}: {s.what} stopped; waiting "
                         f"{self.give_up_s:g} s for it")
            elif s.quiet_since is not None and silent <= self.quiet_s:
                self.say(f"{topic} is back after {s.last - s.quiet_since:.1f} s; going on")
                s.quiet_since = None
            elif s.waits and s.quiet_since is not None and now - s.quiet_since > self.give_up_s:
                self._fail(f"nothing on {topic} for {now - s.quiet_since:.1f} s: {s.what} did not come back")

    def quiet(self, topic: str) -> bool:
        s = self._streams.get(topic)
        return s is not None and s.quiet_since is not None

    def needed(self, topic: str) -> None:
        """The app wants ``topic`` now: if it has stopped (quiet ``NEEDED_QUIET_S``), the run ends."""
        s = self._streams[topic]
        if s.quiet_since is not None and self.clock() - s.last >= NEEDED_QUIET_S:
            self._fail(f"the app needs a frame and nothing came on {topic} for {self.clock() - s.last:.1f} s: "
                       f"{s.what} stopped; the run ends, the arm stopped where it is")

    def _fail(self, text: str) -> None:
        self.failure = text
        raise DeviceError(text)

    def close(self) -> None:
        self._watcher.close()


class Ros2Camera:
    """A :class:`~armsight.vision.frame.CameraSource` on a ROS 2 image topic and its camera_info.

    ``read`` returns the newest frame not yet returned, or the previous :class:`Frame` object again when none
    came since (the camera node then publishes nothing new); it never waits. ``camera_info`` (a file's, with
    ``--camera-info``) replaces the topic's. Stamps are the run's monotonic clock: the driver's header stamp
    moved onto it, or the arrival time when the sender's clock is not this machine's.
    """

    def __init__(self, node, link: DriverLink, topic: str = IMAGE_TOPIC,
                 camera_info: CameraModel | None = None) -> None:
        self.name = f"ros2:{topic}"
        self.topic = topic
        self.info_topic = camera_info_topic(topic)
        self._link = link
        self._fixed_info = camera_info
        self.info: CameraModel | None = camera_info
        self._stream = link.stream(topic, f"the camera driver ({topic})", waits=False)
        self._images = node.create_subscription(topic, IMAGE_TYPE, type_hash(IMAGE_TYPE), IMAGE_QOS,
                                                self._arrived)
        self._infos = node.create_subscription(self.info_topic, INFO_TYPE, type_hash(INFO_TYPE), IMAGE_QOS)
        self._last: Frame | None = None
        self._seq = 0
        self.frames = 0

    def _arrived(self) -> None:
        self._stream.arrived(self._link.clock())

    def _update_info(self) -> None:
        latest = None
        while (got := self._infos.take()) is not None:
            latest = got
        if latest is not None and self._fixed_info is None:
            self.info = camera_model_from_msg(deserialize(latest.payload, INFO_TYPE))

    def poll(self) -> Frame | None:
        """A new frame if one came (None otherwise), without the fault checks."""
        self._update_info()
        got = self._images.take()
        if got is None or self.info is None or time.time_ns() - got.received_ns > MAX_FRAME_AGE_S * 1e9:
            return None
        msg = deserialize(got.payload, IMAGE_TYPE)
        pixels = image_array(msg)
        if msg.encoding == "rgb8":
            pixels = pixels[:, :, ::-1]
        elif msg.encoding != "bgr8":
            raise DeviceError(f"{self.topic}: armsight takes bgr8 or rgb8 images, this one is {msg.encoding}")
        info = self.info
        if (msg.width, msg.height) != (info.width, info.height):
            info = info.scaled(msg.width, msg.height)
        arrival = got.received_ns / 1e9
        stamp = msg.header.stamp.to_seconds()
        if not 0.0 <= arrival - stamp <= CLOCK_SKEW_S:
            stamp = arrival
        # Onto the monotonic clock the run's graph uses (the wall clock's offset from it, now).
        stamp += time.monotonic() - time.time()
        self._seq += 1
        self.frames += 1
        # A writable frame of its own, as every other camera source gives (the payload's view is read-only).
        self._last = Frame(image=np.array(pixels, order="C"), info=info, stamp=stamp, seq=self._seq)
        return self._last

    def read(self) -> Frame | None:
        self._link.check()
        self._link.needed(self.topic)
        frame = self.poll()
        return frame if frame is not None else self._last

    def close(self) -> None:
        for sub in (self._images, self._infos):
            sub.close()


class Ros2ServoBus:
    """A :class:`~armsight.robot.servo_bus.ServoBus` through the vendor's servo controller.

    ``move`` publishes ``ServosPosition`` (unit "pulse") on ``/servo_controller``; ``read_positions`` answers
    from the newest ``/controller_manager/servo_states``; ``stop`` commands every servo to where it last read
    back, in the shortest move. Nothing is sent while the states are quiet or after the controller went away.
    """

    def __init__(self, node, link: DriverLink, servo_ids: Sequence[int]) -> None:
        self._link = link
        self._ids = tuple(servo_ids)
        self._pub = node.create_publisher(SERVO_TOPIC, SERVOS_TYPE, type_hash(SERVOS_TYPE), RELIABLE_QOS)
        self._stream = link.stream(STATES_TOPIC, "the servo controller's read-back")
        self._states = node.create_subscription(STATES_TOPIC, STATES_TYPE, type_hash(STATES_TYPE), RELIABLE_QOS,
                                                self._arrived)
        link.watch(SERVO_TOPIC, EntityKind.SUBSCRIPTION, "servo controller")
        self.positions: dict[int, int] = {}
        self.moves = 0
        self.held = 0  # moves not sent because the controller could not be trusted to get them

    def _arrived(self) -> None:
        self._stream.arrived(self._link.clock())

    def _drain(self) -> None:
        latest = None
        while (got := self._states.take()) is not None:
            latest = got
        if latest is not None:
            states = deserialize(latest.payload, STATES_TYPE).servo_state
            self.positions.update({int(s.id): int(s.position) for s in states})

    def poll(self) -> bool:
        """Take what arrived; whether every servo of the arm has reported at least once."""
        self._drain()
        return all(i in self.positions for i in self._ids)

    def _publish(self, duration_s: float, targets: Sequence[tuple[int, int]]) -> None:
        msg = ServosPosition(float(duration_s), "pulse", [ServoPosition(int(i), float(p)) for i, p in targets])
        self._pub.publish(serialize(msg))

    def move(self, duration_s: float, targets: Sequence[tuple[int, int]]) -> None:
        self._link.check()
        if self._link.quiet(STATES_TOPIC):
            self.held += 1
            return
        self._publish(duration_s, targets)
        self.moves += 1

    def read_positions(self, servo_ids: Sequence[int]) -> dict[int, int]:
        self._link.check()
        self._drain()
        missing = [i for i in servo_ids if i not in self.positions]
        if missing:
            raise DeviceError(f"{STATES_TOPIC} has no state for servo(s) {', '.join(map(str, missing))}")
        return {i: self.positions[i] for i in servo_ids}

    def stop(self) -> None:
        self._drain()
        if not self.positions:
            return
        self._publish(STOP_DURATION_S, [(i, p) for i, p in self.positions.items() if i in self._ids])

    def close(self) -> None:
        for entity in (self._states, self._pub):
            entity.close()
