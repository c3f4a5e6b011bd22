"""World flags shared by the calibration commands (they move the arm: the simulator or the board).

The real arm's workflow, which the simulator at ``--realism realistic|harsh`` plays through with one arm
(``--seed`` draws its errors, so every step sees the same arm): ``calibrate intrinsics`` -> camera_info.yaml;
``calibrate servos --camera-info camera_info.yaml`` -> servo_offsets.yaml; ``calibrate hand-eye`` and
``extrinsics`` with both (``--servo-offsets``) -> transform.yaml; ``calibrate offsets`` -> calibration.yaml;
``calibrate colors`` -> lab_config.yaml; then ``armsight run APP --realism LEVEL --seed N --config-dir DIR``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from armsight.bringup.world import World, WorldOptions, add_profile_argument, open_world
from armsight.cli._ros2 import add_session_arguments, session_options
from armsight.errors import ConfigError
from armsight.sim.realism import add_realism_argument


def add_world_arguments(parser: argparse.ArgumentParser) -> None:
    world = parser.add_argument_group("world")
    world.add_argument("--robot", default="sim",
                       help="'sim' (default), 'board:/dev/rrc' or 'ros2' (the vendor's ROS 2 drivers over rmw_zenoh)")
    world.add_argument("--camera", default=None, help="the real arm's camera: usb:0, file:PATH, ros2:TOPIC")
    world.add_argument("--camera-info", default=None,
                       help="camera_info YAML of the camera (from calibrate intrinsics; default the shipped one)")
    world.add_argument("--servo-offsets", type=Path, default=None, metavar="FILE",
                       help="servo_offsets.yaml from calibrate servos, applied to every command")
    world.add_argument("--seed", type=int, default=0, help="simulated scene seed (and the arm's, with --realism)")
    add_profile_argument(world)
    add_realism_argument(world)
    add_session_arguments(parser.add_argument_group("ROS 2 over Zenoh (--robot ros2)"))


def check_world_arguments(args: argparse.Namespace) -> None:
    if getattr(args, "realism", "nominal") != "nominal" and args.robot != "sim":
        raise ConfigError("--realism is the simulator's; a real arm is as real as it gets", key="--realism",
                          value=args.realism)
    offsets = getattr(args, "servo_offsets", None)
    if offsets is not None and not Path(offsets).is_file():
        raise ConfigError("no such file", file=str(offsets), key="--servo-offsets")


def open_calibration_world(args: argparse.Namespace, scenario=None) -> World:
    """The world the command runs in; under the simulator ``scenario`` (a ScenarioConfig) sets the scene."""
    if args.robot == "none":
        raise ConfigError("calibration moves the arm; use --robot sim or board:PORT", key="--robot", value="none")
    if args.robot == "remote":
        # --robot remote is an app's view of bringup's graph (no bus, no camera of its own); calibration drives
        # the servos and reads the camera itself, which over the network is the ROS 2 world's to do.
        raise ConfigError("calibration drives the arm and its camera itself: use --robot sim, board:PORT or ros2 "
                          "(the arm's ROS 2 driver nodes over rmw_zenoh)", key="--robot", value="remote")
    check_world_arguments(args)
    realism = getattr(args, "realism", "nominal")
    # Under the simulator without a scenario, bringup lays out the default scene for --seed.
    return open_world(WorldOptions(profile=args.profile, robot=args.robot, camera=args.camera,
                                   camera_info=args.camera_info, seed=args.seed,
                                   scenario=scenario if args.robot == "sim" else None,
                                   servo_offsets=getattr(args, "servo_offsets", None), realism=realism,
                                   session=session_options(args) if args.robot == "ros2" else None))


def tag_scenario(args: argparse.Namespace):
    """Under the simulator: the calibration tag switched on, no blocks. None on the real arm."""
    if args.robot != "sim":
        return None
    from armsight.calibration.extrinsics import tag_scene

    return tag_scene(args.seed, getattr(args, "realism", "nominal"))
