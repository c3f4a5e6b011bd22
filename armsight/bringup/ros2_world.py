"""The ROS 2 world: the vendor's own driver nodes on a JetArm whose ROS 2 uses rmw_zenoh.

``--robot ros2`` commands the arm through the vendor's servo controller (``/servo_controller``,
``/controller_manager/servo_states``) and ``--camera ros2:TOPIC`` (default ``/depth_cam/rgb/image_raw``) takes
the images and the camera_info beside them; ``--camera ros2:TOPIC`` alone (``--robot none``) is a camera-only
world. One Zenoh session (``--connect``/``--listen``, ``ROS_DOMAIN_ID``, ``--ros-distro``) carries it all;
armsight's own graph runs in this process on the wall clock, as with the controller board.

Opening waits, saying so, for a router or peer, for the controller's ``/controller_manager/init_finish``
(std_srvs/srv/Trigger, as the course's programs wait for it) and for the first servo states and image; each
wait is bounded and ends in one line naming what did not answer. The kinematics node is not waited for:
armsight computes its own inverse kinematics.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from armsight.bringup.init_finish_wait import wait_init_finish, wait_until
from armsight.bringup.world import World, WorldOptions
from armsight.errors import ConfigError, DeviceError
from armsight.transport.zenoh.config import SessionOptions

ROS2_CAMERA_PREFIX = "ros2:"
CONNECT_WAIT_S = 5.0  # for a router or peer
DRIVER_WAIT_S = 30.0  # for the drivers' init_finish and first messages (a Jetson's launch takes a while)


def is_ros2_camera(camera: str | None) -> bool:
    return camera is not None and camera.startswith(ROS2_CAMERA_PREFIX)


def ros2_camera_topic(camera: str | None) -> str:
    """The image topic of ``--camera ros2:TOPIC`` (the vendor's ``/depth_cam/rgb/image_raw`` without one)."""
    from armsight.devices.ros2_drivers import IMAGE_TOPIC
    from armsight.transport.zenoh import names

    if camera is None:
        return IMAGE_TOPIC
    topic = camera[len(ROS2_CAMERA_PREFIX):].strip()
    if not topic:
        return IMAGE_TOPIC
    topic = topic if topic.startswith("/") else "/" + topic
    try:
        return names.check_full_name(topic, "topic")
    except Exception as exc:  # noqa: BLE001 - the transport's own message, as one line about the flag
        raise ConfigError(f"not a ROS 2 topic name: {exc}", key="--camera", value=camera) from None


def check_ros2_options(options: WorldOptions) -> str:
    """The image topic; refuses mixes this world cannot make (a ROS 2 arm with a local camera)."""
    if options.robot == "ros2" and options.camera is not None and not is_ros2_camera(options.camera):
        raise ConfigError("--robot ros2 takes its images from a ROS 2 topic: give --camera ros2:TOPIC or no "
                          "--camera", key="--camera", value=options.camera)
    if options.robot not in ("ros2", "none"):
        raise ConfigError("a ros2: camera goes with --robot ros2 (or none)", key="--robot", value=options.robot)
    return ros2_camera_topic(options.camera)


def _say(text: str) -> None:
    print(f"armsight: {text}", file=sys.stderr, flush=True)


def _driver_silent(name: str) -> DeviceError:
    return DeviceError(f"{name} did not answer success within {DRIVER_WAIT_S:g} s: is the vendor's driver running, "
                       "on the same ROS_DOMAIN_ID, with rmw_zenoh and this router (and --ros-distro humble for a "
                       "Humble image)?")


def open_ros2_world(options: WorldOptions, say: Callable[[str], None] = _say) -> World:
    from armsight.devices.clock import WallClock
    from armsight.devices.ros2_drivers import (
        CONTROLLER_INIT,
        STATES_TOPIC,
        DriverLink,
        Ros2Camera,
        Ros2ServoBus,
    )
    from armsight.transport.zenoh import names
    from armsight.transport.zenoh.session import ZenohSession

    topic = check_ros2_options(options)
    camera_info = None
    if options.camera_info is not None:
        from armsight.config.camera_info_file import read_camera_info_file

        camera_info = read_camera_info_file(options.camera_info).info
    link_options = options.session if options.session is not None else SessionOptions()
    domain_id = (names.domain_id_from_env() if link_options.domain_id is None
                 else names.check_domain_id(link_options.domain_id))
    session = ZenohSession(link_options.settings, domain_id=domain_id, distro=link_options.distro)
    closers: list[Callable[[], None]] = [session.close]
    try:
        endpoints = " ".join(str(e) for e in link_options.settings.connect)
        wait_until(f"a Zenoh router or peer at {endpoints}", lambda: bool(session.routers() or session.peers()),
              CONNECT_WAIT_S, say, lambda: ConfigError(
                  f"no Zenoh router or peer answers within {CONNECT_WAIT_S:g} s (is `armsight router`, zenohd "
                  "or rmw_zenohd running there?)", key="--connect", value=endpoints))
        node = session.create_node("armsight_world")
        link = DriverLink(session)
        closers.append(link.close)
        bus = None
        if options.robot == "ros2":
            wait_init_finish(node, [CONTROLLER_INIT], DRIVER_WAIT_S, say, _driver_silent)
            bus = Ros2ServoBus(node, link, options.profile.all_servo_ids)
            closers.append(bus.close)
            wait_until(f"the servo states on {STATES_TOPIC}", bus.poll, DRIVER_WAIT_S, say, lambda: DeviceError(
                f"{STATES_TOPIC} sent no state of servos {list(options.profile.all_servo_ids)} within "
                f"{DRIVER_WAIT_S:g} s"))
        camera = Ros2Camera(node, link, topic, camera_info)
        closers.append(camera.close)
        first = {"frame": None}

        def image_ready() -> bool:
            first["frame"] = first["frame"] or camera.poll()
            return first["frame"] is not None

        wait_until(f"images on {topic} and {camera.info_topic}", image_ready, DRIVER_WAIT_S, say, lambda: DeviceError(
            f"no image on {topic} with its camera_info on {camera.info_topic} within {DRIVER_WAIT_S:g} s"))
    except BaseException:
        for close in reversed(closers):
            close()
        raise
    say(f"ROS 2 world: images from {topic}" + (", the arm through /servo_controller" if bus is not None else "")
        + f" (domain {domain_id}, {link_options.distro})")
    if bus is None:
        from armsight.bringup.real_world import NoRobotBus

        bus = NoRobotBus()
    world = World(bus=bus, camera=camera, clock=WallClock(), camera_info=camera.info, profile=options.profile,
                  is_sim=False)
    # Closed last to first: the servos are told to stop (run_app did) before the bus and the session go.
    world.on_close.extend(closers)
    return world
