"""Launch: world -> graph -> camera, servo controller and kinematics nodes -> the app; then run the clock.

:func:`launch` is what ``armsight run`` calls: it opens the world from :class:`WorldOptions`, runs the app
and closes the world. :func:`run_app` runs an app in a world that is already open and leaves it open, so
that an evaluation can read the simulator's ground truth afterwards.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from armsight.apps.base import App, AppContext, AppSpec, json_line
from armsight.bringup.nodes import CAMERA_FPS, CameraNode, KinematicsNode, ServoControllerNode
from armsight.bringup.recording import VideoRecorder, write_windows
from armsight.bringup.world import World, WorldOptions, open_world
from armsight.config.yaml_io import to_plain
from armsight.errors import ConfigError
from armsight.graph import Graph, LogRecord

VIDEO_FPS = 15.0


@dataclass
class RunOptions:
    duration: float | None = None  # seconds of the world's clock; None: the app's default
    json: bool = False  # progress and coordinates as JSON lines
    out: Path | None = None  # the course's windows as PNGs, and summary.json
    video: Path | None = None
    run_dir: Path | None = None  # summary.json (+ video.mp4 unless --video) for apps that record by default
    verbose: bool = False  # INFO logs too (warnings and errors always go to stderr)
    quiet: bool = False  # no progress lines at all (evaluations)
    camera_fps: float = CAMERA_FPS
    video_fps: float = VIDEO_FPS
    config_dir: Path | None = None
    has_arm: bool = True  # False with --robot none: no servo controller or kinematics nodes
    stdout: TextIO | None = None
    stderr: TextIO | None = None


@dataclass
class RunResult:
    summary: dict[str, Any]
    app: App
    graph: Graph
    sim_seconds: float
    files: list[Path] = field(default_factory=list)


def default_run_dir(root: Path = Path("runs")) -> Path:
    return root / datetime.now(UTC).strftime("%Y-%m-%dT%H-%M-%SZ")


def scenario_for(spec: AppSpec, args: Any, seed: int) -> Any:
    """The app's default simulated scene (its ScenarioConfig fields) with the run's seed."""
    from armsight.sim.scenario import ScenarioConfig

    fields = spec.scenario(args) if spec.scenario is not None else {}
    return ScenarioConfig(**{**fields, "seed": seed})


def run_app(spec: AppSpec, settings: Any, world: World, options: RunOptions) -> RunResult:
    out = options.stdout or sys.stdout
    err = options.stderr or sys.stderr

    def emit(text: str, record: dict[str, Any]) -> None:
        if options.quiet:
            return
        print(json_line(record) if options.json else text, file=out, flush=True)

    def log_sink(rec: LogRecord) -> None:
        if options.quiet and rec.level not in ("ERROR",):
            return
        if rec.level in ("WARN", "ERROR") or options.verbose:
            print(rec.format(), file=err, flush=True)

    graph = Graph(world.clock, log_sink=log_sink)
    camera = CameraNode(graph, world, fps=options.camera_fps, on_end=lambda: graph.shutdown("camera ended"))
    if options.has_arm and world.bus is not None:
        ServoControllerNode(graph, world)
        KinematicsNode(graph, world)
    ctx = AppContext(profile=world.profile, is_sim=world.is_sim, emit=emit, config_dir=options.config_dir)
    app = spec.create(graph, ctx, settings)

    video_path = options.video
    if video_path is None and options.run_dir is not None:
        video_path = options.run_dir / "video.mp4"
    recorder = None
    if video_path is not None:
        recorder = _recorder(video_path, options.video_fps, app, camera, world)
        camera.add_frame_listener(lambda msg: recorder.maybe_add(msg.header.stamp))

    start = world.clock.now()
    duration = spec.default_duration if options.duration is None else float(options.duration)
    app.start()
    try:
        graph.run(until=start + duration)
    finally:
        if recorder is not None:
            recorder.close()
    sim_seconds = world.clock.now() - start
    summary = {**app.summary(), ("sim_seconds" if world.is_sim else "seconds"): round(sim_seconds, 3),
               "ended": graph.shutdown_reason or "duration"}
    files: list[Path] = []
    if options.out is not None:
        files += write_windows(Path(options.out), app.windows)
    for folder in {p for p in (options.out, options.run_dir) if p is not None}:
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "summary.json"
        path.write_text(json.dumps(to_plain(summary), indent=2, default=str) + "\n")
        files.append(path)
    if recorder is not None and recorder.frames:
        files.append(recorder.path)
    return RunResult(summary=summary, app=app, graph=graph, sim_seconds=sim_seconds, files=files)


def _recorder(path: Path, fps: float, app: App, camera: CameraNode, world: World) -> VideoRecorder:
    seen = {"updates": -1}

    def left() -> np.ndarray | None:
        # The app's annotated view when it drew one since the last video frame, else the raw wrist view.
        window = app.video_window
        if window and window in app.windows and app.window_updates != seen["updates"]:
            seen["updates"] = app.window_updates
            return app.windows[window]
        return camera.last_image.data if camera.last_image is not None else None

    right: Callable[[], np.ndarray | None] | None = None
    if world.sim is not None and hasattr(world.sim, "render_overview"):
        right = world.sim.render_overview
    return VideoRecorder(path, fps, left, right)


def launch(spec: AppSpec, settings: Any, world_options: WorldOptions, options: RunOptions,
           args: Any = None, target_path: Any = None) -> RunResult:
    """Open the world for ``spec`` (its default scene under the simulator), run, close.

    ``target_path`` (an :class:`armsight.sim.moving_target.PathSpec`, from
    :func:`armsight.bringup.moving_target.target_plan`) moves the scene's moving target along it with the
    sim clock, from when the app starts tracking; it is ignored when the world has no such target."""
    if world_options.robot == "sim" and world_options.scenario is None:
        world_options = replace(world_options, scenario=scenario_for(spec, args, world_options.seed))
    if spec.needs_arm and world_options.robot == "none":
        raise ConfigError(f"{spec.name} moves the arm; give --sim or --robot board:PORT", key="--robot",
                          value="none")
    if world_options.robot == "none":
        options = replace(options, has_arm=False)
    world = open_world(world_options)
    try:
        if target_path is not None and world.sim is not None and getattr(world.sim.scenario, "moving_target", None):
            from armsight.bringup.moving_target import drive_carrier

            spec, _ = drive_carrier(world, spec, target_path)
        return run_app(spec, settings, world, options)
    finally:
        world.close()
