"""``armsight replay``: a vision app on a recorded camera stream, with no arm.

The world is a bag's camera (:class:`armsight.bringup.bag.BagCamera`: every recorded frame with its recorded
stamp and camera info), a bus that refuses to move and a clock that moves only as the graph runs it, from
just before the first frame at the recorded frame rate: a replay is as fast as the app and the same every
time, and on the same frames an app detects what it did live.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from armsight.apps.base import AppSpec
from armsight.bringup.bag import BagCamera, frame_timing
from armsight.bringup.launch import RunOptions, RunResult, run_app
from armsight.bringup.real_world import NoRobotBus
from armsight.bringup.transport_options import TransportOptions, open_transport
from armsight.bringup.world import World
from armsight.errors import ConfigError
from armsight.graph.executor import ManualClock
from armsight.robot.profile import RobotProfile


def open_replay_world(path: Path, profile: RobotProfile) -> tuple[World, float, int]:
    """The bag's world, its camera's frame period (s) and its frame count."""
    first, period, frames = frame_timing(path)
    if period <= 0:
        raise ConfigError("the bag's frames do not move forward in time", key="bag", value=str(path))
    camera = BagCamera(path)
    clock = ManualClock(start=first - period)  # the camera's first tick falls on the first recorded frame
    world = World(bus=NoRobotBus(), camera=camera, clock=clock, camera_info=camera.first_info, profile=profile,
                  is_sim=False)
    world.on_close.append(camera.close)
    return world, period, frames


def replay(spec: AppSpec, settings: Any, path: Path, profile: RobotProfile, options: RunOptions,
           transport: TransportOptions | None = None) -> RunResult:
    """Run ``spec`` on the bag at ``path`` until its last frame (or ``options.duration``); with a Zenoh
    ``transport`` its graph is seen from other processes. ``options.real_time`` keeps the recorded pace (for
    whoever watches); else the replay goes as fast as the app."""
    if spec.needs_arm:
        raise ConfigError(f"{spec.name} moves the arm; replay runs vision apps (no arm)", key="--app",
                          value=spec.name)
    world, period, frames = open_replay_world(path, profile)
    try:
        world.transport = open_transport(transport)
        if world.transport is not None:
            world.on_close.append(world.transport.close)
        duration = options.duration if options.duration is not None else (frames + 1) * period
        return run_app(spec, settings, world,
                       replace(options, duration=duration, camera_fps=1.0 / period, has_arm=False))
    finally:
        world.close()
