"""run an app of the course: armsight run NAME [--sim | --camera SOURCE --robot ROBOT] [app flags]

``armsight run NAME --help`` lists the app's own flags. Apps are the modules of :mod:`armsight.apps`.
Under the simulator the tracking apps' target moves: ``--path {circle,figure8,random_walk,stop_and_go,still}``
(default circle), ``--speed`` m/s (0.05), ``--radius`` m (0.04); on a real robot these are ignored with a warning.

However a run ends it stops the arm, finishes the video and writes ``summary.json`` (with ``--out``, or in
a fresh ``runs/<UTC time>[-N]/`` for apps that record by default) saying how in ``ended``: the app's own
reason ("done"), "duration", "interrupted" (Ctrl-C), "terminated" (SIGTERM) or "error: ...". Exit status:
0 done, or the duration ended an app that runs until then; 3 the duration ran out while the app was still
at work (a warning says what it was doing; a move under way is stopped where the arm is); 2 bad input or a
device error; 130 Ctrl-C; 143 SIGTERM.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

from armsight.apps import flags, load_app
from armsight.apps.base import AppSpec
from armsight.bringup.bag import parse_topics
from armsight.bringup.ending import EXIT_OUT_OF_TIME
from armsight.bringup.launch import RunOptions, default_run_dir, launch
from armsight.bringup.moving_target import add_path_arguments, apply_sim_defaults, plan_from_args
from armsight.bringup.transport_options import add_transport_arguments, transport_options
from armsight.bringup.world import WorldOptions, add_profile_argument
from armsight.cli._ros2 import add_session_arguments, session_options
from armsight.config.servo_offsets_file import FILE_NAME as SERVO_OFFSETS_FILE
from armsight.errors import ConfigError
from armsight.validate import OUT_DIR, OUT_FILE, bind_numbers, positive
from armsight.web.attach import add_dashboard_arguments, attach_dashboard, check_port, dashboard_token


def _common(parser: argparse.ArgumentParser) -> None:
    world = parser.add_argument_group("world")
    world.add_argument("--sim", action="store_true", help="the simulated workcell (the default)")
    world.add_argument("--robot", default=None,
                       help="'sim', 'board:/dev/rrc', 'ros2' (the vendor's ROS 2 drivers over rmw_zenoh), 'remote' "
                            "(the arm's nodes run in armsight bringup elsewhere; with --transport zenoh) or 'none' "
                            "(camera only)")
    world.add_argument("--camera", default=None,
                       help="usb:0, file:PATH (image, video or folder), ros2:TOPIC (a ROS 2 image topic and the "
                            "camera_info beside it)")
    world.add_argument("--camera-info", default=None, help="camera_info YAML of a real camera")
    world.add_argument("--seed", type=int, default=0, help="simulated scene seed")
    from armsight.sim.realism import add_realism_argument

    add_realism_argument(world)
    add_profile_argument(world)
    add_session_arguments(parser.add_argument_group(
        "Zenoh (--transport zenoh, --robot remote, --robot ros2, --camera ros2:TOPIC)"))
    run = parser.add_argument_group("run")
    run.add_argument("--duration", type=positive(), default=None, help="seconds to run (default: the app's)")
    run.add_argument("--json", action="store_true", help="progress and coordinates as JSON lines")
    run.add_argument("--out", type=OUT_DIR, default=None, help="write the course's windows as PNGs here")
    run.add_argument("--video", type=OUT_FILE, default=None, help="write a side-by-side mp4 video")
    run.add_argument("--record", type=OUT_DIR, default=None, metavar="DIR",
                     help="record the run's topics into a new rosbag2 bag (MCAP) in DIR")
    run.add_argument("--topics", default=None, metavar="A,B",
                     help="with --record: only these topics (default: every topic and /rosout)")
    run.add_argument("--config-dir", type=Path, default=None,
                     help="folder with transform.yaml, lab_config.yaml, calibration.yaml, servo_offsets.yaml")
    run.add_argument("--verbose", action="store_true", help="print INFO logs too")
    add_dashboard_arguments(parser)
    add_transport_arguments(parser, session_flags=False)  # the session flags are above


EXIT_STATUS = ("exit status: 0 done (or the duration ended an app that runs until then); 3 the duration ran out "
               "while the app was still at work (the arm is stopped where it is, a warning says what it was "
               "doing); 2 bad input or a device error; 130 Ctrl-C; 143 SIGTERM. However it ends, the arm is "
               "stopped and summary.json says how in 'ended'.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = EXIT_STATUS
    parser.add_argument("name", metavar="NAME", nargs="?", default=None,
                        help="the app (camera_view, color_sorting, ...)")
    parser.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    _common(parser)


def world_options(args: argparse.Namespace, needs_arm: bool) -> WorldOptions:
    robot = args.robot
    if args.sim:
        if robot not in (None, "sim"):
            raise ConfigError("--sim and --robot name two different arms", key="--robot", value=robot)
        if args.camera is not None:
            raise ConfigError("--sim uses the simulated wrist camera; drop --camera", key="--camera",
                              value=args.camera)
        robot = "sim"
    robot_given = robot is not None
    if robot is None:
        robot = "none" if args.camera is not None else "sim"
    if args.realism != "nominal" and robot != "sim":
        raise ConfigError("--realism is the simulator's; a real arm is as real as it gets", key="--realism",
                          value=args.realism)
    if robot == "none" and needs_arm:
        if not robot_given:
            # Naming a value the user never typed ('none') sends them looking for it.
            raise ConfigError(f"this app moves the arm, and --camera {args.camera} brings no arm: add "
                              "--robot board:PORT for a real one, or drop --camera to use the simulator",
                              key="--robot")
        raise ConfigError("this app moves the arm; give --robot board:PORT or --sim", key="--robot", value=robot)
    ros2 = robot == "ros2" or (args.camera or "").startswith("ros2:")
    transport = transport_options(args)
    if robot == "remote" and not transport.zenoh:
        raise ConfigError("--robot remote reaches the arm's nodes over the network: add --transport zenoh",
                          key="--transport", value=transport.kind)
    if robot == "remote" and args.camera is not None:
        raise ConfigError("--robot remote uses the camera of the remote world; drop --camera", key="--camera",
                          value=args.camera)
    return WorldOptions(profile=args.profile, robot=robot, camera=args.camera, camera_info=args.camera_info,
                        seed=args.seed, realism=args.realism, session=session_options(args) if ros2 else None,
                        transport=transport)


def app_parser(spec: AppSpec) -> argparse.ArgumentParser:
    """``armsight run NAME``'s parser: the common flags, the app's (from its settings dataclass) and, for a
    tracking app, the moving target's."""
    full = argparse.ArgumentParser(prog=f"armsight run {spec.name}", description=spec.summary, epilog=EXIT_STATUS)
    _common(full)
    if spec.settings_type is not None:
        flags.add_flags(full.add_argument_group(spec.name), spec.settings_type)
    if spec.moving_target is not None:
        add_path_arguments(full.add_argument_group("moving target (simulator only)"))
    return bind_numbers(full)


def main(args: argparse.Namespace) -> int:
    if args.name is None or args.name.startswith("-"):
        from armsight.apps import app_names

        print("usage: armsight run NAME [--sim | --camera SOURCE --robot ROBOT] [flags]; "
              "`armsight run NAME --help` lists an app's flags.\napps: " + ", ".join(app_names()),
              file=sys.stderr)
        return 2
    spec = load_app(args.name)
    full = app_parser(spec)
    tracker = spec.moving_target is not None
    ns = full.parse_args(args.rest, namespace=argparse.Namespace(**{
        k: v for k, v in vars(args).items() if k not in ("name", "rest", "_module", "group", "command")}))
    # Every setting is checked before the world opens: nothing moves on bad input.
    wopts = world_options(ns, spec.needs_arm)
    if ns.config_dir is not None and (ns.config_dir / SERVO_OFFSETS_FILE).is_file():  # from calibrate servos
        wopts = replace(wopts, servo_offsets=ns.config_dir / SERVO_OFFSETS_FILE)
    if ns.config_dir is not None and ns.camera_info is None and (ns.config_dir / "camera_info.yaml").is_file():
        wopts = replace(wopts, camera_info=str(ns.config_dir / "camera_info.yaml"))  # from calibrate intrinsics
    plan = None
    if tracker:
        plan, warning = plan_from_args(spec, ns, is_sim=wopts.robot == "sim")
        if warning:
            print(f"armsight: warning: {warning}", file=sys.stderr, flush=True)
        if plan is not None:
            apply_sim_defaults(plan, ns)
    if ns.topics is not None and ns.record is None:
        raise ConfigError("--topics says what --record records; give --record DIR", key="--topics",
                          value=ns.topics)
    bag_topics = parse_topics(ns.topics)
    if ns.record is not None and ns.record.exists():
        raise ConfigError("the bag folder exists already; rosbag2 writes a new one", key="--record",
                          value=str(ns.record))
    if ns.camera_info is not None:
        from armsight.config.camera_info_file import read_camera_info_file

        read_camera_info_file(ns.camera_info)  # a bad file is refused here, before the camera opens
    if ns.config_dir is not None:
        # Said at start, so a folder that gives nothing (or a .yml the run ignores) is not found out later.
        from armsight.config.config_dir import config_dir_files

        used = config_dir_files(ns.config_dir)
    settings = flags.from_args(spec.settings_type, ns) if spec.settings_type is not None else None
    if ns.config_dir is not None:  # once the settings read them: a bad file is still a one-line error
        for line in used.lines():
            print(f"armsight: {line}", file=sys.stderr, flush=True)
        for text in used.warnings():
            print(f"armsight: warning: {text}", file=sys.stderr, flush=True)
    run_dir = None
    if spec.records_by_default and ns.out is None:
        run_dir = default_run_dir()
    attach = None
    if ns.dashboard:
        check_port(ns.port)
        ns.token = dashboard_token(ns.host, ns.token)
        attach = attach_dashboard(ns.host, ns.port, ns.token, labels=_labels(ns.config_dir),
                                  lab_config=getattr(ns, "lab_config", None), config_dir=ns.config_dir)
    record = {"app": spec.name, **vars(ns)}
    record.pop("token", None)  # a secret stays out of summary.json
    options = RunOptions(duration=ns.duration, json=ns.json, out=ns.out, video=ns.video, run_dir=run_dir,
                         verbose=ns.verbose, config_dir=ns.config_dir, seed=ns.seed,
                         record=record, bag=ns.record, bag_topics=bag_topics, attach=attach,
                         # Others watch and steer the run (a browser, another process): at their pace.
                         real_time=(ns.dashboard or wopts.transport.zenoh) and not ns.fast)
    result = launch(spec, settings, wopts, options, args=ns, target_path=None if plan is None else plan.path)
    if ns.json:
        print(json.dumps({"summary": result.summary}, default=str), flush=True)
    else:
        for key, value in result.summary.items():
            if isinstance(value, list | dict):
                continue
            print(f"{key}: {value}")
        for path in result.files:
            print(f"wrote {path}")
    return EXIT_OUT_OF_TIME if result.out_of_time else 0


def _labels(config_dir: Path | None) -> tuple[str, ...]:
    """The workcell catalogue's block labels: the dashboard's choices for set_target."""
    from armsight.config.catalogue import catalogue_for

    return tuple(b.label for b in catalogue_for(config_dir).blocks)
