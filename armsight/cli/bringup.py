"""run the world's nodes for apps elsewhere: armsight bringup (--sim | --robot board:PORT --camera usb:0)

The camera (``depth_cam``), servo controller (``controller_manager``) and kinematics (``kinematics``) nodes,
with the vendor's names and ``init_finish`` services, on rmw_zenoh (``--transport zenoh``, the default here):
``armsight run APP --robot remote --transport zenoh`` runs an app against them from this or another machine,
and ROS 2 tools see them. Under ``--sim`` the simulator runs at the wall clock's pace and publishes ``/clock``.
When the app commanding the arm disappears, or says nothing for 2 s in the middle of a move, the arm is
stopped; bringup keeps running and takes the next app. Runs until Ctrl-C or SIGTERM (or ``--duration``).
"""

from __future__ import annotations

import argparse
import json

from armsight.bringup.transport_options import add_transport_arguments, transport_options
from armsight.bringup.world import WorldOptions, add_profile_argument
from armsight.errors import ConfigError
from armsight.validate import positive

DEFAULT_SCENE = "color_sorting"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__.split("\n", 1)[1].strip()
    world = parser.add_argument_group("world")
    world.add_argument("--sim", action="store_true", help="the simulated workcell (the default)")
    world.add_argument("--robot", default=None, help="'sim' or 'board:/dev/rrc'")
    world.add_argument("--camera", default=None, help="with a real arm: usb:0 or file:PATH")
    world.add_argument("--camera-info", default=None, help="camera_info YAML of a real camera")
    world.add_argument("--seed", type=int, default=0, help="simulated scene seed")
    world.add_argument("--scene", default=DEFAULT_SCENE, metavar="APP",
                       help=f"under --sim: lay out this app's default scene (default {DEFAULT_SCENE})")
    from armsight.sim.realism import add_realism_argument

    add_realism_argument(world)
    add_profile_argument(world)
    parser.add_argument("--duration", type=positive(), default=None, help="seconds to run (default: until stopped)")
    parser.add_argument("--json", action="store_true", help="the summary at the end as JSON")
    parser.add_argument("--verbose", action="store_true", help="print INFO logs too")
    add_transport_arguments(parser)
    parser.set_defaults(transport="zenoh")


def world_options(args: argparse.Namespace) -> WorldOptions:
    robot = args.robot
    if args.sim:
        if robot not in (None, "sim"):
            raise ConfigError("--sim and --robot name two different arms", key="--robot", value=robot)
        robot = "sim"
    robot = robot or "sim"
    if robot == "sim" and args.camera is not None:
        raise ConfigError("--sim uses the simulated wrist camera; drop --camera", key="--camera", value=args.camera)
    if robot != "sim" and not robot.startswith("board:"):
        raise ConfigError("bringup runs the arm's own nodes: --sim or --robot board:PORT", key="--robot", value=robot)
    if args.realism != "nominal" and robot != "sim":
        raise ConfigError("--realism is the simulator's", key="--realism", value=args.realism)
    transport = transport_options(args)
    if not transport.zenoh:
        raise ConfigError("bringup serves the world's nodes to other processes: it needs --transport zenoh",
                          key="--transport", value=transport.kind)
    scenario = None
    if robot == "sim":
        from armsight.apps import load_app
        from armsight.bringup.launch import scenario_for

        scenario = scenario_for(load_app(args.scene), args, args.seed, args.realism)
    return WorldOptions(profile=args.profile, robot=robot, camera=args.camera, camera_info=args.camera_info,
                        seed=args.seed, scenario=scenario, realism=args.realism, transport=transport)


def main(args: argparse.Namespace) -> int:
    from armsight.bringup.serve import ServeOptions, serve

    wopts = world_options(args)
    result = serve(wopts, ServeOptions(duration=args.duration, verbose=args.verbose))
    summary = {"ended": result.ended, "seconds": result.seconds, "moves": result.moves,
               "camera_frames": result.camera_frames, "guard_stops": result.guard_stops}
    if args.json:
        print(json.dumps({"summary": summary}), flush=True)
    else:
        for key, value in summary.items():
            print(f"{key}: {value}")
    return 0
