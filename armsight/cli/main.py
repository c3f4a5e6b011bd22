"""The ``armsight`` command. Each subcommand lives in its own module, imported only when used.

A command module exposes ``add_arguments(parser)`` and ``main(args) -> int``; its parser's help is the
module docstring's first line. Errors that are the user's to fix (:class:`ArmsightError`) print in one
line without a traceback and exit with status 2.

Signals unwind like exceptions, through every ``finally`` and ``close`` (the servos stop, the video and
summary.json are written): Ctrl-C (SIGINT) exits with status 130, SIGTERM (``kill``, systemd,
``docker stop``) with 143. ``armsight run`` exits with 3 when its duration ran out while the app was still
at work (see ``armsight run --help``).
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from armsight.errors import ArmsightError, Interrupted, Terminated, raise_now_or_deferred
from armsight.validate import bind_numbers

# group -> command -> (module, one-line help). ``run`` takes the app's name as its first argument.
COMMANDS: dict[str, dict[str, tuple[str, str]]] = {
    "run": {"": ("armsight.cli.run", "run an app of the course (colour sorting, tracking, ...)")},
    "dashboard": {"": ("armsight.web.remote", "a dashboard attached to running graphs over Zenoh (--transport zenoh)")},
    "replay": {"": ("armsight.cli.replay", "run a vision app on a recorded bag's camera stream (no arm)")},
    "bag": {"info": ("armsight.cli.bag_info", "summarise a rosbag2 bag: topics, types, counts, duration, size")},
    "bringup": {"": ("armsight.cli.bringup", "run the world's nodes (camera, servo controller, kinematics) for "
                                             "apps elsewhere, over Zenoh")},
    "router": {"": ("armsight.cli.router", "run a Zenoh router for --transport zenoh (loopback unless --listen)")},
    "topic": {
        "list": ("armsight.cli.topic_list", "the topics of every rmw_zenoh peer (armsight or ROS 2)"),
        "info": ("armsight.cli.topic_info", "a topic's type, publisher and subscription counts"),
        "echo": ("armsight.cli.topic_echo", "print a topic's messages as YAML, like ros2 topic echo"),
        "hz": ("armsight.cli.topic_hz", "a topic's rate: average, min, max, std dev, window"),
        "pub": ("armsight.cli.topic_pub", "publish a message given as YAML"),
    },
    "service": {
        "list": ("armsight.cli.service_list", "the services of every rmw_zenoh peer (armsight or ROS 2)"),
        "call": ("armsight.cli.service_call", "call a service with a YAML request, print the response"),
    },
    "node": {
        "list": ("armsight.cli.node_list", "the nodes of every rmw_zenoh peer (armsight or ROS 2)"),
    },
    "sim": {
        "snapshot": ("armsight.cli.sim_snapshot", "render a seeded scene: wrist.png, overview.png, scene.json"),
        "move": ("armsight.cli.sim_move", "move the simulated arm and read the pulses back"),
        "export": ("armsight.cli.sim_export", "write the scene's MJCF (scene.xml + textures) for MuJoCo's viewer"),
    },
    "robot": {
        "fk": ("armsight.cli.robot_fk", "forward kinematics from pulses"),
        "ik": ("armsight.cli.robot_ik", "inverse kinematics with the pose-target pitch search"),
        "workspace": ("armsight.cli.robot_workspace", "draw the reachable table region"),
        "doctor": ("armsight.cli.robot_doctor", "check the controller board and every servo"),
        "move": ("armsight.cli.robot_move", "move the real arm with one bus-servo frame and read back"),
    },
    "geometry": {
        "pixel-to-world": ("armsight.cli.geometry_pixel_to_world", "map a pixel onto a table-parallel plane"),
    },
    "calibrate": {
        "intrinsics": ("armsight.cli.calibrate_intrinsics", "chessboard intrinsics -> camera_info YAML"),
        "extrinsics": ("armsight.cli.calibrate_extrinsics",
                       "calibration tag at the observation pose -> transform.yaml"),
        "hand-eye": ("armsight.cli.calibrate_hand_eye",
                     "several poses looking at the tag -> hand-camera transform"),
        "offsets": ("armsight.cli.calibrate_offsets", "blocks at known points -> calibration.yaml"),
        "servos": ("armsight.cli.calibrate_servos", "the tag at many poses -> servo zero offsets (servo_offsets.yaml)"),
        "colors": ("armsight.cli.calibrate_colors", "labelled frames -> lab_config.yaml colour thresholds"),
    },
    "bench": {
        "ik": ("armsight.bench.ik", "IK pitch-search speed against ikpy, round-trip error"),
        "sim": ("armsight.bench.sim", "physics steps/s, render time, real-time factor with the camera"),
        "vision": ("armsight.bench.vision", "sorting detection speed and accuracy against ground truth"),
        "board": ("armsight.bench.board", "controller protocol against the board emulator, decoder fuzz"),
        "wire": ("armsight.bench.wire", "ROS 2 CDR speed: a camera frame and the other messages, both ways"),
        "transport": ("armsight.bench.transport",
                      "Zenoh between two processes: image rate and latency, service round trip, CPU"),
        "dashboard": ("armsight.web.bench", "the dashboard in headless Chromium: fps, frame latency, server CPU"),
    },
    "eval": {
        "localization": ("armsight.eval.localization", "pixel-to-world error over simulated scenes"),
        "sorting": ("armsight.eval.sorting", "colour sorting success over simulated scenes"),
        "tracking": ("armsight.eval.tracking", "tracking error on a moving target"),
        "faults": ("armsight.eval.faults", "doctor, move and an app against the board emulator's link faults"),
    },
}

GROUP_HELP = {
    "run": "run an app",
    "bag": "rosbag2 bags (armsight run APP --record DIR writes one)",
    "topic": "ROS 2 topics over Zenoh (rmw_zenoh peers), like ros2 topic",
    "service": "ROS 2 services over Zenoh (rmw_zenoh peers), like ros2 service",
    "node": "ROS 2 nodes over Zenoh (rmw_zenoh peers), like ros2 node",
    "sim": "the simulated JetArm workcell",
    "robot": "kinematics and the real arm",
    "geometry": "camera geometry",
    "calibrate": "calibration tools (simulator or real arm)",
    "bench": "speed measurements (print JSON)",
    "eval": "long evaluations against the simulator's ground truth",
}


def _load(module: str):
    return importlib.import_module(module)


def build_parser(argv: list[str]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="armsight", description="Eyes for a desktop robot arm (JetArm, real or simulated).")
    groups = parser.add_subparsers(dest="group", metavar="GROUP")
    groups.required = True
    # Only the chosen command's module is imported, so a broken or slow module never taxes the others.
    chosen_group = argv[0] if argv else None
    chosen_cmd = argv[1] if len(argv) > 1 else None
    for group, commands in COMMANDS.items():
        if "" in commands:
            module, help_ = commands[""]
            gp = groups.add_parser(group, help=help_)
            if group == chosen_group:
                _load(module).add_arguments(gp)
            gp.set_defaults(_module=module)
            continue
        gp = groups.add_parser(group, help=GROUP_HELP[group])
        sub = gp.add_subparsers(dest="command", metavar="COMMAND")
        sub.required = True
        for cmd, (module, help_) in commands.items():
            cp = sub.add_parser(cmd, help=help_)
            if group == chosen_group and cmd == chosen_cmd:
                _load(module).add_arguments(cp)
            cp.set_defaults(_module=module)
    return bind_numbers(parser)


def _raise_terminated(signum: int, frame: Any) -> None:
    raise_now_or_deferred(Terminated(signum))


def _raise_interrupted(signum: int, frame: Any) -> None:
    raise_now_or_deferred(Interrupted())


@contextmanager
def signals_unwind() -> Iterator[None]:
    """While a command runs, SIGTERM raises :class:`Terminated` and SIGINT :class:`Interrupted` (a
    KeyboardInterrupt), so both unwind through every ``finally``; the previous handlers come back after.
    A signal the process was told to ignore stays ignored."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for signum, handler in ((signal.SIGTERM, _raise_terminated), (signal.SIGINT, _raise_interrupted)):
        prev = signal.getsignal(signum)
        if prev in (signal.SIG_DFL, signal.default_int_handler):
            previous[signum] = prev
            signal.signal(signum, handler)
    try:
        yield
    finally:
        for signum, prev in previous.items():
            signal.signal(signum, prev)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    with signals_unwind():
        return _main(argv)


def _main(argv: list[str]) -> int:
    try:
        parser = build_parser(argv)
        args, extra = parser.parse_known_args(argv)
        if extra:
            # argparse would print the top-level usage; the command's own is the one that helps.
            where = " ".join(p for p in ("armsight", getattr(args, "group", None), getattr(args, "command", None))
                             if p)
            raise ArmsightError(f"unrecognized arguments: {' '.join(extra)} (see {where} --help)")
        return int(_load(args._module).main(args) or 0)
    except ArmsightError as exc:
        print(f"armsight: error: {exc}", file=sys.stderr)
        return 2
    except Terminated as exc:
        print("armsight: terminated", file=sys.stderr)
        return int(exc.code)
    except KeyboardInterrupt:
        print("armsight: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # Only a closed stdout (``armsight ... | head``) is the reader's doing; any other pipe (a serial
        # port, a child process) is a real error.
        if not _stdout_reader_gone():
            raise
        # Point stdout at devnull so that the interpreter's final flush does not raise again.
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


def _stdout_reader_gone() -> bool:
    """Whether stdout is a pipe whose reader has closed it. Flushing alone cannot tell: the write that failed
    may have emptied the buffer, and then a flush succeeds although the reader is gone."""
    import select

    try:
        sys.stdout.flush()
    except BrokenPipeError:
        return True
    except (OSError, ValueError):
        return False
    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(events & select.POLLERR for _, events in poller.poll(0))
    except (OSError, ValueError, AttributeError):
        return False

if __name__ == "__main__":
    sys.exit(main())
