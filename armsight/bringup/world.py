"""The world an app runs in: a servo bus, a camera source and a clock, simulated or real.

``bringup`` plays the part of ROS launch files: from the flags (``--robot sim`` (default) or
``--robot board:/dev/rrc`` or ``--robot ros2``; ``--camera usb:0`` / ``file:PATH`` / ``ros2:TOPIC``;
``--camera-info FILE``) it builds the world, then the graph and the app. Apps only ever see the interfaces below.

The simulated world lives in :mod:`armsight.bringup.sim_world`, the real one in
:mod:`armsight.bringup.real_world`, the vendor's ROS 2 drivers in :mod:`armsight.bringup.ros2_world`; this
module only defines the shape and dispatches.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from armsight.config.servo_offsets_file import read_servo_offsets
from armsight.errors import ConfigError
from armsight.geometry.camera_model import CameraModel
from armsight.robot.profile import RobotProfile
from armsight.robot.profile_registry import DEFAULT_PROFILE, get_profile, profile_names
from armsight.robot.servo_bus import DeviatedServoBus, ServoBus
from armsight.vision.frame import CameraSource


@runtime_checkable
class Clock(Protocol):
    """Simulated time under the simulator (a run is then a pure function of its inputs), wall time on
    the real arm. ``sleep`` advances simulated time (stepping the physics) or waits for real."""

    def now(self) -> float: ...

    def sleep(self, seconds: float) -> None: ...


@dataclass
class World:
    bus: ServoBus
    camera: CameraSource
    clock: Clock
    camera_info: CameraModel
    profile: RobotProfile
    is_sim: bool = True
    # Only under the simulator: the Workcell, for ground truth, overview video and scripted targets.
    sim: Any = None
    # Only under the simulator, for a tracking app: what moves its target (sim.moving_target.CarrierDriver).
    carrier: Any = None
    # Called once when the run ends (stops servos, releases the camera, frees the renderer).
    on_close: list[Callable[[], None]] = field(default_factory=list)
    # The graph's transport when it is not the in-process default (--transport zenoh); the graph closes it.
    transport: Any = None
    # --robot remote: the world's reach over the network (bringup.world_link.WorldLink), for the app (its
    # AppContext.link): a move a drop cut short is sent again when the world is back.
    link: Any = None

    def close(self) -> None:
        while self.on_close:
            self.on_close.pop()()


@dataclass
class WorldOptions:
    profile: RobotProfile  # the arm (``--profile``, armsight.robot.profile_registry)
    robot: str = "sim"  # "sim", "board:/dev/rrc", "ros2" (the vendor's ROS 2 drivers) or "none"
    camera: str | None = None  # None: the robot's own camera (sim wrist camera); "usb:0", "file:PATH", "ros2:TOPIC"
    camera_info: str | None = None  # camera_info YAML for a real camera
    seed: int = 0
    scenario: Any = None  # armsight.sim.scenario.ScenarioConfig under the simulator
    # servo_offsets.yaml (armsight calibrate servos): deviations the bus adds to every command
    servo_offsets: Path | None = None
    realism: str = "nominal"  # the simulator's realism level (armsight.sim.realism) for the default scenario
    # --robot ros2 / --camera ros2:TOPIC: the Zenoh session's flags (transport.zenoh.config.SessionOptions;
    # None: the defaults, a router on 127.0.0.1:7447)
    session: Any = None
    # --transport (armsight.bringup.transport_options.TransportOptions); None: in process
    transport: Any = None


def add_profile_argument(parser: Any) -> None:
    """``--profile NAME``: every command that touches an arm takes it. The parsed value is the
    :class:`RobotProfile` itself (an unknown name is refused with the list while parsing)."""
    parser.add_argument("--profile", type=get_profile, default=DEFAULT_PROFILE, metavar="NAME",
                        help=f"robot profile: {', '.join(profile_names())} (default {DEFAULT_PROFILE})")


def open_world(options: WorldOptions) -> World:
    # Read before the world opens, so that a bad file fails with nothing to close.
    deviation = read_servo_offsets(options.servo_offsets) if options.servo_offsets is not None else None
    if options.robot == "remote":
        from armsight.bringup.remote_world import open_remote_world

        return open_remote_world(options)
    if options.robot == "sim":
        from armsight.bringup.sim_world import open_sim_world

        return _with_transport(_with_deviations(open_sim_world(options), deviation), options)
    if options.robot == "ros2" or (options.camera or "").startswith("ros2:"):
        from armsight.bringup.ros2_world import open_ros2_world

        return _with_transport(_with_deviations(open_ros2_world(options), deviation), options)
    if options.robot.startswith("board:") or options.robot == "none":
        from armsight.bringup.real_world import open_real_world

        return _with_transport(_with_deviations(open_real_world(options), deviation), options)
    raise ConfigError("unknown robot; use 'sim', 'board:/dev/rrc', 'ros2', 'remote' or 'none'", key="--robot",
                      value=options.robot)


def _with_transport(world: World, options: WorldOptions) -> World:
    """The graph's Zenoh transport, when asked for, opened with the world and closed with it at the latest."""
    if options.transport is not None and options.transport.zenoh and world.transport is None:
        from armsight.bringup.transport_options import open_transport

        try:
            world.transport = open_transport(options.transport)
        except BaseException:
            world.close()
            raise
        world.on_close.append(world.transport.close)
    return world


def _with_deviations(world: World, deviation: dict[int, int] | None) -> World:
    if deviation is not None:
        world.bus = DeviatedServoBus(world.bus, deviation)
    return world
