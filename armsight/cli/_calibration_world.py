"""World flags shared by the calibration commands (they move the arm: the simulator or the board)."""

from __future__ import annotations

import argparse

from armsight.bringup.world import World, WorldOptions, add_profile_argument, open_world
from armsight.cli._ros2 import add_session_arguments, session_options
from armsight.errors import ConfigError


def add_world_arguments(parser: argparse.ArgumentParser) -> None:
    world = parser.add_argument_group("world")
    world.add_argument("--robot", default="sim",
                       help="'sim' (default), 'board:/dev/rrc' or 'ros2' (the vendor's ROS 2 drivers over rmw_zenoh)")
    world.add_argument("--camera", default=None, help="the real arm's camera: usb:0, file:PATH, ros2:TOPIC")
    world.add_argument("--camera-info", default=None, help="camera_info YAML of a real camera")
    world.add_argument("--seed", type=int, default=0, help="simulated scene seed")
    add_profile_argument(world)
    add_session_arguments(parser.add_argument_group("ROS 2 over Zenoh (--robot ros2)"))


def open_calibration_world(args: argparse.Namespace, scenario=None) -> World:
    """The world the command runs in; under the simulator ``scenario`` (a ScenarioConfig) sets the scene."""
    if args.robot == "none":
        raise ConfigError("calibration moves the arm; use --robot sim or board:PORT", key="--robot", value="none")
    # Under the simulator without a scenario, bringup lays out the default scene for --seed.
    return open_world(WorldOptions(profile=args.profile, robot=args.robot, camera=args.camera,
                                   camera_info=args.camera_info,
                                   seed=args.seed, scenario=scenario if args.robot == "sim" else None,
                                   session=session_options(args) if args.robot == "ros2" else None))


def tag_scenario(args: argparse.Namespace):
    """Under the simulator: the calibration tag switched on, no blocks. None on the real arm."""
    if args.robot != "sim":
        return None
    from armsight.calibration.extrinsics import tag_scene

    return tag_scene(args.seed)
