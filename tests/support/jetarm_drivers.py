"""A stand-in for the JetArm vendor's ROS 2 driver nodes, for the tests: ``python jetarm_drivers.py ENDPOINT``.

It plays the arm the way the vendor's drivers do, over rmw_zenoh and under the vendor's names and types only
(nothing of armsight's bringup or graph): the simulated workcell, stepped at the wall clock's pace, is the arm.

- node ``depth_cam``: ``/depth_cam/rgb/image_raw`` (sensor_msgs/msg/Image, bgr8, best effort keep last 1) and
  ``/depth_cam/rgb/camera_info`` (sensor_msgs/msg/CameraInfo) from the wrist camera at ``--fps``, wall-clock
  stamps;
- node ``controller_manager``: takes ``/servo_controller`` (servo_controller_msgs/msg/ServosPosition, unit
  "pulse") and moves the simulated servos, publishes ``/controller_manager/servo_states``
  (servo_controller_msgs/msg/ServoStateList) at ``--state-hz`` and serves ``/controller_manager/init_finish``
  (std_srvs/srv/Trigger) once it is ready;
- node ``kinematics``: serves ``/kinematics/init_finish`` (the vendor's kinematics node has more; nothing here
  needs it).

Stdin commands, one a line: ``images off`` / ``images on`` (the camera stops and resumes publishing). When
stdin closes (or on SIGTERM) it prints ``truth`` and the blocks' final positions as JSON, and exits. ``ready``
is printed once everything is declared; each command received is counted in ``truth``.

With ``--controller-process`` the ``controller_manager`` node runs in a child process of its own (this script
with ``--controller-child``), as the vendor's servo controller and camera driver are separate launches on the
JetArm: a test can kill the controller alone (its pid is printed as ``controller pid N`` before ``ready``) while
the camera goes on. The child only speaks for the controller: it passes every command to this process over its
stdout (JSON lines) and publishes the servo states it is sent on its stdin; the workcell stays here. The child
holds no renderer, so it dies at once when killed; a process that renders can take seconds of a loaded
machine's time to unmap its memory before its sockets close, and until then no peer can tell it is gone.
"""

from __future__ import annotations

import argparse
import json
import queue
import signal
import subprocess
import sys
import threading
import time

import numpy as np

from armsight.bringup.sim_world import open_workcell
from armsight.robot.profile_registry import get_profile
from armsight.sim.scenario import ScenarioConfig
from armsight.transport.zenoh.config import SessionSettings
from armsight.transport.zenoh.qos import IMAGE_QOS, QoSProfile
from armsight.transport.zenoh.session import ZenohSession
from armsight.wire import deserialize, serialize, type_hash
from armsight.wire.image import image_from_array
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.msgs.sensor_msgs import CameraInfo
from armsight.wire.msgs.servo_controller_msgs import ServoState, ServoStateList
from armsight.wire.msgs.std_msgs import Header
from armsight.wire.msgs.std_srvs import Trigger

IMAGE = ("/depth_cam/rgb/image_raw", "sensor_msgs/msg/Image")
INFO = ("/depth_cam/rgb/camera_info", "sensor_msgs/msg/CameraInfo")
SERVOS = ("/servo_controller", "servo_controller_msgs/msg/ServosPosition")
STATES = ("/controller_manager/servo_states", "servo_controller_msgs/msg/ServoStateList")
TRIGGER = "std_srvs/srv/Trigger"
SERVO_IDS = (1, 2, 3, 4, 5, 10)
VOLTAGE_MV = 12000


def stamp_now() -> Time:
    return Time.from_nanoseconds(time.time_ns())


class Drivers:
    def __init__(self, args: argparse.Namespace) -> None:
        self.cell = open_workcell(ScenarioConfig(seed=args.seed, labels=args.labels.split(",")),
                                  get_profile("jetarm"))
        settings = SessionSettings.from_flags(connect=[args.endpoint], listen=["tcp/127.0.0.1:0"])
        self.session = ZenohSession(settings, distro=args.ros_distro)
        self.wake = threading.Event()
        cam = self.session.create_node("depth_cam")
        self.image_pub = cam.create_publisher(*IMAGE, type_hash(IMAGE[1]), IMAGE_QOS)
        self.info_pub = cam.create_publisher(*INFO, type_hash(INFO[1]), IMAGE_QOS)
        self.controller: ControllerProcess | None = None
        self.servers = []
        if args.controller_process:
            self.controller = ControllerProcess(args, self.wake)
        else:
            self.commands, self.state_pub, init_server = controller_node(self.session, self.wake)
            self.servers.append(init_server)
        kin = self.session.create_node("kinematics")
        self.servers.append(kin.create_service("/kinematics/init_finish", TRIGGER, type_hash(TRIGGER), self.wake.set))
        self.period = 1.0 / args.fps
        self.state_period = 1.0 / args.state_hz
        self.images_on = True
        self.goals: dict[int, int] = {}
        self.counts = {"moves": 0, "images": 0, "states": 0, "init_calls": 0}

    def command(self, line: str) -> None:
        if line.strip() == "images off":
            self.images_on = False
        elif line.strip() == "images on":
            self.images_on = True

    def move(self, duration: float, targets: list[tuple[int, int]]) -> None:
        self.cell.bus.move(max(duration, 0.02), targets)
        self.goals.update(targets)
        self.counts["moves"] += 1

    def step(self, now: float) -> None:
        if self.controller is not None:
            for kind, duration, targets in self.controller.take():
                if kind == "move":
                    self.move(duration, targets)
                else:
                    self.counts["init_calls"] += 1
        else:
            while (got := self.commands.take()) is not None:
                self.move(*servo_command(got.payload))
        for server in self.servers:
            while (request := server.take_request()) is not None:
                self.counts["init_calls"] += 1
                request.respond(serialize(Trigger.Response(True, "init finished")))

    def publish_state(self) -> None:
        pulses = self.cell.bus.read_positions(SERVO_IDS)
        goals = {i: self.goals.get(i, pulses[i]) for i in SERVO_IDS}
        if self.controller is not None:
            self.controller.send_state(goals, pulses)
        else:
            self.state_pub.publish(state_message(goals, pulses))
        self.counts["states"] += 1

    def publish_image(self) -> None:
        frame = self.cell.wrist_camera.read()
        stamp = stamp_now()
        info = frame.info
        p = np.zeros((3, 4))
        p[:, :3] = info.K
        self.info_pub.publish(serialize(CameraInfo(
            Header(stamp, info.frame_id), info.height, info.width, "plumb_bob", np.array(info.D, float),
            np.array(info.K, float).reshape(-1), np.eye(3).reshape(-1), p.reshape(-1))))
        self.image_pub.publish(serialize(image_from_array(frame.image, "bgr8", stamp, info.frame_id)))
        self.counts["images"] += 1

    def run(self, stop: threading.Event) -> None:
        start_wall, start_sim = time.monotonic(), self.cell.now()
        next_image = next_state = start_wall
        while not stop.is_set():
            now = time.monotonic()
            behind = start_sim + (now - start_wall) - self.cell.now()
            if behind > 0:
                self.cell.advance(behind)
            self.step(now)
            if now >= next_state:
                self.publish_state()
                next_state = max(next_state + self.state_period, now)
            if now >= next_image:
                if self.images_on:
                    self.publish_image()
                next_image = max(next_image + self.period, now)
            self.wake.wait(max(0.0, min(next_image, next_state) - time.monotonic()))
            self.wake.clear()

    def truth(self) -> dict:
        blocks = [{"label": b.label, "position": [round(float(v), 4) for v in b.position]}
                  for b in self.cell.ground_truth().blocks]
        return {"blocks": blocks, **self.counts}

    def close(self) -> None:
        if self.controller is not None:
            self.controller.close()
        self.session.close()
        self.cell.close()


def controller_node(session: ZenohSession, wake: threading.Event):
    """The ``controller_manager`` node's endpoints: its command subscription, its state publisher and its
    init_finish server, each waking ``wake``."""
    ctl = session.create_node("controller_manager")
    return (ctl.create_subscription(*SERVOS, type_hash(SERVOS[1]), QoSProfile(), wake.set),
            ctl.create_publisher(*STATES, type_hash(STATES[1]), QoSProfile()),
            ctl.create_service("/controller_manager/init_finish", TRIGGER, type_hash(TRIGGER), wake.set))


def servo_command(payload) -> tuple[float, list[tuple[int, int]]]:
    """A ``/servo_controller`` message's duration and (servo id, pulse) targets."""
    msg = deserialize(payload, SERVOS[1])
    return float(msg.duration), [(int(p.id), int(round(p.position))) for p in msg.position]


def state_message(goals: dict[int, int], pulses: dict[int, int]) -> bytes:
    states = [ServoState(i, goals[i], pulses[i], goals[i] - pulses[i], VOLTAGE_MV) for i in SERVO_IDS]
    return serialize(ServoStateList(Header(stamp_now(), ""), states))


class ControllerProcess:
    """The ``controller_manager`` node in a child process (``--controller-child``), seen from the workcell's."""

    def __init__(self, args: argparse.Namespace, wake: threading.Event) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, __file__, args.endpoint, "--controller-child", "--ros-distro", args.ros_distro],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
        if self.proc.stdout.readline().strip() != "ready":
            raise SystemExit("the controller process did not start")
        print(f"controller pid {self.proc.pid}", flush=True)
        self.wake = wake
        self.got: queue.Queue = queue.Queue()
        self.alive = True
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            got = json.loads(line)
            self.got.put((got["kind"], got.get("duration", 0.0), [tuple(t) for t in got.get("targets", [])]))
            self.wake.set()
        self.alive = False  # killed, or ended: nothing more is commanded

    def take(self) -> list[tuple[str, float, list[tuple[int, int]]]]:
        out = []
        while not self.got.empty():
            out.append(self.got.get())
        return out

    def send_state(self, goals: dict[int, int], pulses: dict[int, int]) -> None:
        if not self.alive:
            return
        try:
            self.proc.stdin.write(json.dumps({"goals": goals, "pulses": pulses}) + "\n")
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            self.alive = False

    def close(self) -> None:
        try:
            self.proc.stdin.close()
        except (BrokenPipeError, OSError):
            pass
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def controller_child(args: argparse.Namespace) -> None:
    """The controller_manager node alone: commands out on stdout, states in on stdin (one JSON line each)."""
    settings = SessionSettings.from_flags(connect=[args.endpoint], listen=["tcp/127.0.0.1:0"])
    session = ZenohSession(settings, distro=args.ros_distro)
    wake = threading.Event()
    commands, state_pub, server = controller_node(session, wake)
    stop = threading.Event()
    out = threading.Lock()

    def say(record: dict) -> None:
        with out:
            sys.stdout.write(json.dumps(record) + "\n")
            sys.stdout.flush()

    def read_states() -> None:
        for line in sys.stdin:
            got = json.loads(line)
            state_pub.publish(state_message({int(k): v for k, v in got["goals"].items()},
                                            {int(k): v for k, v in got["pulses"].items()}))
        stop.set()
        wake.set()

    threading.Thread(target=read_states, daemon=True).start()
    print("ready", flush=True)
    try:
        while not stop.is_set():
            wake.wait(0.5)
            wake.clear()
            while (got := commands.take()) is not None:
                duration, targets = servo_command(got.payload)
                say({"kind": "move", "duration": duration, "targets": targets})
            while (request := server.take_request()) is not None:
                request.respond(serialize(Trigger.Response(True, "init finished")))
                say({"kind": "init"})
    finally:
        session.close()


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("endpoint")
    parser.add_argument("--labels", default="red")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--state-hz", type=float, default=50.0)
    parser.add_argument("--ros-distro", default="jazzy", help="humble: the JetArm image's (no type hashes in keys)")
    parser.add_argument("--controller-process", action="store_true",
                        help="the controller_manager node in a child process of its own")
    parser.add_argument("--controller-child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.controller_child:
        controller_child(args)
        return
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    drivers = Drivers(args)

    def read_stdin() -> None:
        for line in sys.stdin:
            drivers.command(line)
        stop.set()

    threading.Thread(target=read_stdin, daemon=True).start()
    print("ready", flush=True)
    try:
        drivers.run(stop)
        print("truth " + json.dumps(drivers.truth()), flush=True)
    finally:
        drivers.close()


if __name__ == "__main__":
    main()
