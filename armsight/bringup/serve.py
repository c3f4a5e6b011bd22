"""``armsight bringup``: the world's nodes alone, for apps in other processes or on other machines.

The camera (``depth_cam``), the servo controller (``controller_manager``) and the kinematics service
(``kinematics``) run on a graph that leaves the process (Zenoh, rmw_zenoh's wire format), with the vendor's
node names and their ``init_finish`` services; under the simulator the simulator runs too, at the wall
clock's pace, and publishes ``/clock``. Apps come and go (``armsight run APP --robot remote``): the servo
controller stops the arm when the one commanding it disappears, and bringup takes the next.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any, TextIO

from armsight.bringup.ending import ended_by
from armsight.bringup.launch import _paced, _stop_arm
from armsight.bringup.nodes import CameraNode, ClockNode, KinematicsNode, ServoControllerNode
from armsight.bringup.world import World, WorldOptions, open_world
from armsight.errors import ConfigError
from armsight.graph import Graph, LogRecord


@dataclass
class ServeOptions:
    duration: float | None = None  # seconds of the world's clock; None: until Ctrl-C or SIGTERM
    verbose: bool = False
    stdout: TextIO | None = None
    stderr: TextIO | None = None


@dataclass
class ServeResult:
    ended: str
    seconds: float
    moves: int
    camera_frames: int
    guard_stops: list[str]


def serve(world_options: WorldOptions, options: ServeOptions) -> ServeResult:
    """Open the world, run its nodes until the duration (or a signal), stop the arm, close."""
    if world_options.transport is None or not world_options.transport.zenoh:
        raise ConfigError("bringup serves the world's nodes to other processes: it needs --transport zenoh",
                          key="--transport", value="inprocess")
    out = options.stdout or sys.stdout
    err = options.stderr or sys.stderr

    def log_sink(rec: LogRecord) -> None:
        if rec.level in ("WARN", "ERROR") or options.verbose:
            print(rec.format(), file=err, flush=True)

    world = open_world(world_options)
    try:
        return _serve(world, options, log_sink, out, err)
    finally:
        world.close()


def _serve(world: World, options: ServeOptions, log_sink: Any, out: TextIO, err: TextIO) -> ServeResult:
    graph = Graph(world.clock, log_sink=log_sink, transport=world.transport)
    camera = CameraNode(graph, world)
    controller = ServoControllerNode(graph, world, guard=True)
    KinematicsNode(graph, world)
    advance = None
    if world.sim is not None:
        clock_node = ClockNode(graph)
        clock_node.tick()
        advance = clock_node.advancing(_paced(world))
    start = world.clock.now()
    until = math.inf if options.duration is None else start + float(options.duration)
    nodes = "depth_cam, controller_manager, kinematics" + (", simulator (/clock)" if advance else "")
    print(f"armsight bringup: nodes {nodes} up; Zenoh session {world.transport.session.zid}; waiting for apps "
          "(Ctrl-C ends)", file=out, flush=True)
    failure: BaseException | None = None
    try:
        graph.run(until=until, advance=advance)
    except BaseException as exc:  # Ctrl-C, SIGTERM: stop the arm first
        failure = exc
    stopped = _stop_arm(world, err)
    result = ServeResult(
        ended="duration" if failure is None else ended_by(failure),
        seconds=round(world.clock.now() - start, 3), moves=controller.moves, camera_frames=camera.frames,
        guard_stops=list(controller.guard_stops))
    graph.close()
    if stopped is not None and failure is not None:
        print(f"armsight bringup: {result.ended}: the arm was stopped", file=err, flush=True)
    if failure is not None:
        raise failure
    return result
