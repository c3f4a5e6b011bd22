"""Launch: world -> graph -> camera, servo controller and kinematics nodes -> the app; then run the clock.

:func:`launch` is what ``armsight run`` calls: it opens the world from :class:`WorldOptions`, runs the app
and closes the world. :func:`run_app` runs an app in a world that is already open and leaves it open, so
that an evaluation can read the simulator's ground truth afterwards.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from armsight.apps.base import App, AppContext, AppSpec, json_line
from armsight.bringup.ending import (
    LastMove,
    MoveWatch,
    config_files_used,
    ended_by,
    plain_options,
    unique_run_dir,
    write_json_atomic,
)
from armsight.bringup.nodes import CAMERA_FPS, CameraNode, ClockNode, KinematicsNode, ServoControllerNode
from armsight.bringup.recording import VideoRecorder, WindowSink, write_windows
from armsight.bringup.world import World, WorldOptions, open_world
from armsight.config.yaml_io import to_plain
from armsight.errors import ConfigError
from armsight.graph import Graph, LogRecord
from armsight.graph.executor import ManualClock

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
    seed: int | None = None  # recorded in summary.json
    record: dict[str, Any] | None = None  # the command's options, recorded in summary.json
    bag: Path | None = None  # --record: a rosbag2 bag of the run's topics
    bag_topics: list[str] | None = None  # --topics: only these (None: every topic)
    # A client of the graph from a layer above (the dashboard): called with the graph, the app and, under the
    # simulator, the run's SimControl (pause, new scene, target path; else None) once they exist, in the
    # executor's thread; what it returns is called when the run has ended.
    attach: Callable[[Graph, App, Any], Callable[[], None] | None] | None = None
    # Under the simulator or on a replayed bag, keep the clock at the wall clock's pace (a person or another
    # process watches).
    real_time: bool = False


@dataclass
class RunResult:
    summary: dict[str, Any]
    app: App
    graph: Graph
    sim_seconds: float
    files: list[Path] = field(default_factory=list)
    out_of_time: bool = False  # the duration ran out while the app was still at work (exit status 3)
    windows: dict[str, np.ndarray] = field(default_factory=dict)  # the latest of each window (with --out)


def default_run_dir(root: Path = Path("runs")) -> Path:
    """A fresh ``runs/<UTC time>[-N]/``, created now (two runs started in the same second get two)."""
    return unique_run_dir(root)


def scenario_for(spec: AppSpec, args: Any, seed: int, realism: str = "nominal") -> Any:
    """The app's default simulated scene (its ScenarioConfig fields) with the run's seed and realism level."""
    from armsight.sim.scenario import ScenarioConfig

    fields = spec.scenario(args) if spec.scenario is not None else {}
    return ScenarioConfig(**{**fields, "seed": seed, "realism": realism})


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

    # The servo controller's moves go through a watch, so that a move the run's end cuts short is known.
    bus = world.bus
    watch = MoveWatch(bus, world.clock) if bus is not None else None
    if watch is not None:
        world.bus = watch
    graph = Graph(world.clock, log_sink=log_sink, transport=world.transport)
    # A video file plays at its own rate and, unless --duration says otherwise, to its end.
    file_fps = float(getattr(world.camera, "fps", 0.0) or 0.0)
    file_frames = int(getattr(world.camera, "frame_count", 0) or 0)
    camera_fps = file_fps if file_fps > 0 and options.camera_fps == CAMERA_FPS else options.camera_fps
    # --robot remote: the camera and the arm's nodes are another process's (armsight bringup).
    camera = (CameraNode(graph, world, fps=camera_fps, on_end=lambda: graph.shutdown("camera ended"))
              if world.camera is not None else None)
    if options.has_arm and world.bus is not None:
        ServoControllerNode(graph, world)
        KinematicsNode(graph, world)
    clock_node = ClockNode(graph) if world.is_sim and world.sim is not None and world.transport is not None else None
    ctx = AppContext(profile=world.profile, is_sim=world.is_sim, emit=emit, config_dir=options.config_dir,
                     link=world.link)
    app = spec.create(graph, ctx, settings)
    control = None
    if options.attach is not None and world.sim is not None:
        from armsight.bringup.sim_control import SimControl

        control = SimControl(world, graph, world.carrier, app)
    detach = options.attach(graph, app, control) if options.attach is not None else None

    bag = None
    if options.bag is not None:
        from armsight.bringup.bag import BagRecorder

        bag = BagRecorder(graph, options.bag, options.bag_topics)

    video_path = options.video
    if video_path is None and options.run_dir is not None:
        video_path = options.run_dir / "video.mp4"
    # --out's PNGs and the video's wrist panel are clients of the app's window topics like any other.
    topics = app.window_topics()
    watch_windows = {k: v for k, v in topics.items() if options.out is not None or
                     (video_path is not None and k == app.video_window)}
    sink = WindowSink(graph, watch_windows) if watch_windows else None
    recorder = None
    if video_path is not None:
        recorder = _recorder(video_path, options.video_fps, app, sink, camera, world)
        if camera is not None:
            camera.add_frame_listener(lambda msg: recorder.maybe_add(msg.header.stamp_s))
        elif sink is not None and app.video_window in watch_windows:
            # --robot remote: the camera is bringup's, and its frames come here only while the app looks (a
            # subscription of the video's own would keep 30 images a second crossing the network in the middle
            # of every move, which the moves' timing cannot afford): the video takes the app's view as it
            # draws each frame it received.
            sink.add_update_listener(app.video_window, recorder.maybe_add)

    start = world.clock.now()
    duration = spec.default_duration if options.duration is None else float(options.duration)
    if options.duration is None and file_fps > 0 and file_frames > 0:
        duration = (file_frames + 2) / camera_fps  # the camera's end (one read past the last frame) ends the run
    if options.out is not None:
        Path(options.out).mkdir(parents=True, exist_ok=True)  # up front: a run cut short still leaves it
    failure: BaseException | None = None
    try:
        if bag is not None:
            bag.start()
        app.start()
        advance = _paced(world) if options.real_time and _steps_its_clock(world) else None
        if control is not None:
            advance = control.advance(advance or world.clock.sleep)
        if clock_node is not None:
            advance = clock_node.advancing(advance or world.clock.sleep)  # type: ignore[attr-defined]
        graph.run(until=start + duration, advance=advance)
    except BaseException as exc:  # Ctrl-C, SIGTERM (errors.Terminated), errors: end the run cleanly first
        failure = exc
    if detach is not None:
        try:
            detach()
        except Exception as exc:  # noqa: BLE001 - the run's end matters more than a client's
            print(f"armsight: warning: {exc}", file=err, flush=True)
    now = world.clock.now()
    in_flight = watch.in_flight(now) if watch is not None else None
    stopped_at = _stop_arm(world, err)
    world.bus = bus
    if recorder is not None:
        try:
            recorder.close()
        except Exception as exc:  # noqa: BLE001 - a video that cannot be finished must not hide the run's end
            print(f"armsight: warning: could not finish the video {recorder.path}: {exc}", file=err, flush=True)
    if bag is not None:
        try:
            bag.close()
        except Exception as exc:  # noqa: BLE001 - as the video: say so, finish the run
            print(f"armsight: warning: could not finish the bag {bag.path}: {exc}", file=err, flush=True)
    sim_seconds = now - start
    ended = ended_by(failure) if failure is not None else (graph.shutdown_reason or "duration")
    summary = {**app.summary(), ("sim_seconds" if world.is_sim else "seconds"): round(sim_seconds, 3),
               "ended": ended}
    out_of_time = False
    if failure is None and not graph.shutdown_reason:
        busy = _unfinished_tasks(app)
        if busy:
            out_of_time = True
            summary["unfinished"] = _say_out_of_time(app, busy, in_flight, duration, now, err)
    elif failure is not None and getattr(failure, "at", None) is not None and stopped_at is not None:
        print(f"armsight: {ended}: the arm was stopped {max(0.0, stopped_at - failure.at):.3f} s after the signal "
              f"(wall time {stopped_at:.6f})", file=err, flush=True)
    if bus is not None and options.has_arm:
        summary["arm_stopped"] = stopped_at is not None
    if recorder is not None:
        summary["video_frames"] = recorder.frames
    if bag is not None:
        summary["bag"] = {**bag.summary(), "camera_frames": camera.frames if camera is not None else 0}
    if options.seed is not None:
        summary["seed"] = options.seed
    if options.record is not None:
        summary["options"] = plain_options(options.record)
        summary["config_files"] = config_files_used(options.record)
    # The run is over: its nodes go, and calls from other threads still waiting are refused, not left hanging.
    graph.close()
    files: list[Path] = []
    try:
        if options.out is not None:
            files += write_windows(Path(options.out), sink.latest if sink is not None else {})
        for folder in {p for p in (options.out, options.run_dir) if p is not None}:
            files.append(write_json_atomic(Path(folder) / "summary.json", to_plain(summary)))
    except BaseException:
        if failure is None:
            raise
        print("armsight: warning: could not write the run's files", file=err, flush=True)
    if recorder is not None and recorder.frames:
        files.append(recorder.path)
    if bag is not None:
        files.append(bag.path)
    if failure is not None:
        raise failure
    return RunResult(summary=summary, app=app, graph=graph, sim_seconds=sim_seconds, files=files,
                     out_of_time=out_of_time, windows=dict(sink.latest) if sink is not None else {})


def _steps_its_clock(world: World) -> bool:
    """Whether the world's time moves only as the run steps it (the simulator, a replayed bag's clock), so
    that a run can go faster than the wall clock."""
    return (world.is_sim and world.sim is not None) or isinstance(world.clock, ManualClock)


def _paced(world: World) -> Callable[[float], None]:
    """The simulator's step, then a wait until the wall clock has caught up with the sim clock (a step that
    takes longer than real time is not made up for later: the pace restarts from there)."""
    mark = {"wall": time.monotonic(), "sim": world.clock.now()}

    def advance(seconds: float) -> None:
        world.clock.sleep(seconds)  # type: ignore[attr-defined]
        ahead = (world.clock.now() - mark["sim"]) - (time.monotonic() - mark["wall"])
        if ahead > 0:
            time.sleep(ahead)
        elif ahead < -0.25:
            mark["wall"], mark["sim"] = time.monotonic(), world.clock.now()

    return advance


def _stop_arm(world: World, err: TextIO) -> float | None:
    """Stop the servos where they are; the wall time it was done (None: there is no arm, or it failed)."""
    if world.bus is None:
        return None
    try:
        world.bus.stop()
    except Exception as exc:  # noqa: BLE001 - a port that is gone cannot stop anything; say so, go on
        print(f"armsight: warning: could not stop the arm: {exc}", file=err, flush=True)
        return None
    return time.time()


def _unfinished_tasks(app: App) -> list[str]:
    """The app's sequences still running (a pick, a path): it had not finished its job."""
    return [t.name for t in getattr(app, "_tasks", []) if not t.done]


def _say_out_of_time(app: App, tasks: list[str], move: LastMove | None, duration: float, now: float,
                     err: TextIO) -> dict[str, Any]:
    last = next((e for e in reversed(app.events) if any(k in e for k in ("step", "event"))), None)
    doing = f"task {', '.join(tasks)}"
    if last is not None:
        doing += f"; last progress: {last.get('step') or last.get('event')} at t={last.get('t')}"
    text = f"the run's {duration:g} s ran out while {app.get_name()} was still at work ({doing})"
    info: dict[str, Any] = {"tasks": tasks}
    if move is not None:
        left = move.remaining(now)
        ids = ",".join(str(i) for i, _ in move.targets)
        text += (f"; its last move (servos {ids}, sent {now - move.sent_at:.3f} s before the end) had {left:.2f} s "
                 "to go: the arm was stopped where it was")
        info["move_cut_short"] = {"targets": [list(t) for t in move.targets], "duration": move.duration_s,
                                  "remaining": round(left, 3)}
    print(f"armsight: warning: {text}", file=err, flush=True)
    return info


def _recorder(path: Path, fps: float, app: App, sink: WindowSink | None, camera: CameraNode | None,
              world: World) -> VideoRecorder:
    seen = {"updates": -1}

    def left() -> np.ndarray | None:
        # The app's annotated view when it drew one since the last video frame, else the raw wrist view.
        window = app.video_window
        if sink is not None and window in sink.latest and sink.updates[window] != seen["updates"]:
            seen["updates"] = sink.updates[window]
            return sink.latest[window]
        return camera.last_image.data if camera is not None and camera.last_image is not None else None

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
        world_options = replace(world_options, scenario=scenario_for(spec, args, world_options.seed,
                                                                       world_options.realism))
    if spec.needs_arm and world_options.robot == "none":
        raise ConfigError(f"{spec.name} moves the arm; give --sim or --robot board:PORT", key="--robot",
                          value="none")
    if world_options.robot == "none":
        options = replace(options, has_arm=False)
    world = open_world(world_options)
    try:
        if target_path is not None and world.sim is not None and getattr(world.sim.scenario, "moving_target", None):
            from armsight.bringup.moving_target import drive_carrier

            spec, world.carrier = drive_carrier(world, spec, target_path)
        return run_app(spec, settings, world, options)
    finally:
        world.close()
