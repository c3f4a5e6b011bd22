"""tracking error on a moving target: armsight eval tracking --app NAME --path circle --speed 0.05 --duration 20

Runs a tracking app in the simulated workcell with its target on a scripted carrier path
(:mod:`armsight.sim.moving_target`) and measures, against the simulator's ground truth:

- ``rms_err_px``, ``p95_err_px``: the distance of the target's true projected centre (the top face's centre
  of a block or tag block, the centre of the face picture) from the image centre, on every frame after a
  settling period (``--settle``, 2 s) counted from when the app starts tracking;
- ``lost_frames``: frames of that period on which the app did not find its target;
- ``latency_ms_median``: wall time from a frame's arrival (the camera source returning it) to the servo
  command it causes (the servo bus receiving the move), over every frame that caused one;
- the pipeline's delay on the run's own clock, frame time -> command -> servo motion:
  ``frame_to_command_ms_median`` (a frame's stamp to the command it causes; 0 under the simulator, whose
  clock stands still while an app computes) and ``servo_lag_ms`` (how late the servos' true positions follow
  a line through the commands sent to them: the shift that fits them best, per servo of the arm, the base
  first; the predictive tracker's ``--servo-lag`` is the same quantity);
- where the error comes from: ``bias_px`` (its mean, x and y), ``detection_bias_px`` (the mean of the app's
  found centre less the true one: what no controller can remove), ``jitter_rms_px`` (the error less its
  running mean over half a second: frame-to-frame noise) and ``slow_rms_px`` (that running mean less the
  bias: lag behind the target and overshoot).

The carrier waits at the path's start while the arm goes to the tracking start pose, then its path clock
starts with the app's tracking. Which path for which app (table paths centred where the start pose's optical
axis meets the target's top face, the face's upright path where the face start pose looks, KCF's default
region) is :func:`armsight.bringup.moving_target.target_plan`, the same one ``armsight run`` uses.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from armsight.bringup.moving_target import apply_sim_defaults, target_plan, tracking_apps
from armsight.bringup.world import add_profile_argument
from armsight.errors import ConfigError
from armsight.figures import print_figures
from armsight.geometry.transforms import invert_T, transform_points
from armsight.robot.profile import RobotProfile
from armsight.validate import OUT_FILE, non_negative, positive

__all__ = ["evaluate", "run_tracking"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from armsight.sim.moving_target import PATH_KINDS

    parser.add_argument("--app", required=True, choices=tracking_apps(), help="the tracking app")
    parser.add_argument("--path", default="circle", choices=PATH_KINDS, help="the carrier's path")
    parser.add_argument("--speed", type=non_negative(), default=0.05, help="m/s along the path")
    parser.add_argument("--radius", type=positive(), default=0.04, help="path size (circle radius), m")
    parser.add_argument("--duration", type=positive(), default=20.0, help="seconds of tracking (simulated)")
    parser.add_argument("--settle", type=non_negative(), default=2.0, help="seconds not scored at the start")
    parser.add_argument("--seed", type=int, default=0, help="scene and random-walk seed")
    add_profile_argument(parser)
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    from armsight.sim.realism import add_realism_argument

    add_realism_argument(parser)
    parser.add_argument("--video", type=OUT_FILE, default=None, help="also write the run's video here")
    parser.add_argument("app_args", nargs="*", help="the app's own flags after --, e.g. -- --color green")


@dataclass
class Probe:
    """Wraps the world's camera and bus: drives the carrier, records ground truth and latencies."""

    cell: Any
    driver: Any  # armsight.sim.moving_target.CarrierDriver, started when the app starts tracking
    target_offset: np.ndarray  # from the carrier's origin to the scored point, world frame
    app: Any = None
    duration: float = 20.0
    arrival: float | None = None
    truth: list[tuple[float, float, tuple[float, float], bool]] = field(default_factory=list)
    seen: dict[int, bool] = field(default_factory=dict)  # frame stamp (ns) -> the app found its target
    found: dict[int, tuple[float, float]] = field(default_factory=dict)  # frame stamp (ns) -> the app's centre
    latencies_s: list[float] = field(default_factory=list)
    # (sim time, servo id -> pulse) of every move while tracking, and the arm's true pulses at every frame
    commands: list[tuple[float, dict[int, int]]] = field(default_factory=list)
    arm: list[tuple[float, np.ndarray]] = field(default_factory=list)
    command_delays_s: list[float] = field(default_factory=list)
    last_stamp: float | None = None

    def tracking(self) -> bool:
        return bool(self.app is not None and getattr(self.app, "tracking", False))

    @property
    def t0(self) -> float | None:
        return self.driver.t0

    def before_frame(self) -> None:
        now = self.cell.now()
        if self.t0 is None and self.tracking():
            self.driver.start(now)
        self.driver.update(now)
        if self.t0 is not None and self.driver.path_time(now) >= self.duration and self.app is not None:
            self.app.graph.shutdown("evaluation done")

    def after_frame(self, frame: Any) -> None:
        if self.t0 is not None:
            gt = self.cell.ground_truth()
            p_cam = transform_points(invert_T(gt.T_world_cam), gt.target.position + self.target_offset)
            uv = self.cell.camera_info.project(p_cam)  # through the workcell's camera, lens and all
            px = (float(uv[0]), float(uv[1]))
            self.truth.append((float(frame.stamp), float(frame.stamp) - self.t0, px, bool(p_cam[2] > 0)))
            self.arm.append((float(frame.stamp), self.true_pulses()))
        self.arrival = time.perf_counter()
        self.last_stamp = float(frame.stamp)

    def true_pulses(self) -> np.ndarray:
        """Where servos 1..n of the arm truly are (from the simulated joints), in pulses."""
        profile = self.cell.profile
        angles = self.cell.joint_angles_deg()
        return np.array([float(j.pulse(a)) for j, a in zip(profile.joints, angles, strict=True)])

    def on_move(self, targets: Any) -> None:
        if self.t0 is not None and self.tracking():
            self.commands.append((self.cell.now(), {int(i): int(p) for i, p in targets}))
        if self.arrival is not None and self.tracking():
            self.latencies_s.append(time.perf_counter() - self.arrival)
            self.arrival = None  # one latency per frame: its first move
            if self.last_stamp is not None:
                self.command_delays_s.append(self.cell.now() - self.last_stamp)


class ProbedCamera:
    def __init__(self, inner: Any, probe: Probe) -> None:
        self.inner = inner
        self.probe = probe

    def read(self) -> Any:
        self.probe.before_frame()
        frame = self.inner.read()
        if frame is not None:
            self.probe.after_frame(frame)
        return frame

    def close(self) -> None:
        self.inner.close()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


class ProbedBus:
    def __init__(self, inner: Any, probe: Probe) -> None:
        self.inner = inner
        self.probe = probe

    def move(self, duration_s: float, targets: Any) -> None:
        self.probe.on_move(targets)
        self.inner.move(duration_s, targets)

    def read_positions(self, servo_ids: Any) -> dict[int, int]:
        return self.inner.read_positions(servo_ids)

    def stop(self) -> None:
        self.inner.stop()


def _open_world(scenario: Any, profile: RobotProfile) -> Any:
    from armsight.bringup.world import WorldOptions, open_world

    return open_world(WorldOptions(profile=profile, robot="sim", seed=scenario.seed, scenario=scenario))


@dataclass
class TrackingRun:
    metrics: dict[str, Any]
    app: Any  # the TrackingApp, with its per-frame records and events
    probe: Probe


def evaluate(app: str, path: str = "circle", speed: float = 0.05, radius: float = 0.04, duration: float = 20.0,
             settle: float = 2.0, seed: int = 0, app_args: list[str] | None = None,
             video: str | None = None, *, profile: RobotProfile, realism: str = "nominal") -> dict[str, Any]:
    """The measured figures (see the module docstring)."""
    return run_tracking(app, path, speed, radius, duration, settle, seed, app_args, video, profile=profile,
                        realism=realism).metrics


def stamp_ns(t: float) -> int:
    """A stamp to the nanosecond: the app sees each frame's stamp through its Header (builtin_interfaces/Time),
    the probe as the world's float; both are the same nanosecond."""
    return round(float(t) * 1e9)


def run_tracking(app: str, path: str = "circle", speed: float = 0.05, radius: float = 0.04,
                 duration: float = 20.0, settle: float = 2.0, seed: int = 0, app_args: list[str] | None = None,
                 video: str | None = None, wrap_path: Callable[[Any], Any] | None = None, *,
                 profile: RobotProfile, realism: str = "nominal") -> TrackingRun:
    """Run and score one app; ``wrap_path`` may replace the scripted path by anything with ``pose(t)``
    (given the path the arguments describe, e.g. to take the target out of view for a while)."""
    from armsight.apps import flags, load_app
    from armsight.bringup.launch import RunOptions, run_app
    from armsight.sim.moving_target import CarrierDriver, CarrierPath
    from armsight.sim.scenario import ScenarioConfig

    apps = tracking_apps()
    if app not in apps:
        raise ConfigError(f"not a tracking app; use one of {', '.join(apps)}", key="--app", value=app)
    if duration <= 0 or settle < 0 or settle >= duration:
        raise ConfigError("need duration > settle >= 0", key="--duration/--settle", value=(duration, settle))
    spec = load_app(app)
    plan = target_plan(spec, path=path, speed=speed, radius=radius, seed=seed, profile=profile)
    # The app's own flags, given after --: parsed by the app's settings dataclass.
    parser = argparse.ArgumentParser(prog=f"armsight eval tracking --app {app} --")
    if spec.settings_type is not None:
        flags.add_flags(parser, spec.settings_type)
    ns = parser.parse_args(list(app_args or []))
    ns.profile = profile
    fields = spec.scenario(ns) if spec.scenario is not None else {}
    scenario = ScenarioConfig(**{**fields, "seed": seed, "overview_camera": video is not None, "realism": realism})
    apply_sim_defaults(plan, ns)
    target_offset = plan.target_offset
    carrier_path: Any = CarrierPath(plan.path)
    settings = flags.from_args(spec.settings_type, ns) if spec.settings_type is not None else None
    if wrap_path is not None:
        carrier_path = wrap_path(carrier_path)

    world = _open_world(scenario, profile)
    try:
        probe = Probe(cell=world.sim, driver=CarrierDriver(world.sim, carrier_path, autostart=False),
                      target_offset=target_offset, duration=duration)
        world.camera = ProbedCamera(world.camera, probe)
        world.bus = ProbedBus(world.bus, probe)

        def create(graph: Any, ctx: Any, s: Any) -> Any:
            probe.app = spec.create(graph, ctx, s)
            # Scored as the frames come: the app keeps only its latest records.
            probe.app.state.listeners.append(lambda rec: probe.seen.__setitem__(stamp_ns(rec.stamp),
                                                                               rec.center is not None))
            probe.app.state.listeners.append(
                lambda rec: rec.center is None or probe.found.__setitem__(stamp_ns(rec.stamp), tuple(rec.center)))
            return probe.app

        options = RunOptions(duration=duration + 15.0, quiet=True, video=None if video is None else Path(video))
        result = run_app(replace(spec, create=create), settings, world, options)
    finally:
        world.close()
    app_obj = result.app
    if probe.t0 is None:
        raise ConfigError("the app never started tracking", key="--app", value=app)

    seen = probe.seen
    w, h = world.camera_info.width, world.camera_info.height
    errs, lost, xy, found_less_true = [], 0, [], []
    for stamp, t, px, in_front in probe.truth:
        if t < settle or t > duration + 1e-9:
            continue
        errs.append(float(np.hypot(px[0] - w / 2, px[1] - h / 2)) if in_front else float("inf"))
        if in_front:
            xy.append((px[0] - w / 2, px[1] - h / 2))
        if not seen.get(stamp_ns(stamp), False):
            lost += 1
        elif stamp_ns(stamp) in probe.found and in_front:
            c = probe.found[stamp_ns(stamp)]
            found_less_true.append((c[0] - px[0], c[1] - px[1]))
    errs_a = np.array(errs)
    lat = np.array(probe.latencies_s) * 1e3
    delays = np.array(probe.command_delays_s) * 1e3
    metrics = {
        "frames": len(errs),
        "rms_err_px": round(float(np.sqrt(np.mean(errs_a ** 2))), 2) if len(errs) else None,
        "p95_err_px": round(float(np.percentile(errs_a, 95)), 2) if len(errs) else None,
        "lost_frames": lost,
        "latency_ms_median": round(float(np.median(lat)), 3) if len(lat) else None,
        "frame_to_command_ms_median": round(float(np.median(delays)), 3) if len(delays) else None,
        "servo_lag_ms": servo_lags_ms(probe.commands, probe.arm, since=probe.t0 + settle),
        **error_breakdown(np.array(xy).reshape(-1, 2), np.array(found_less_true).reshape(-1, 2)),
    }
    return TrackingRun(metrics=metrics, app=app_obj, probe=probe)


# The running mean that splits the error into its slow part and its jitter: half a second of frames.
JITTER_WINDOW_FRAMES = 15


def error_breakdown(xy: np.ndarray, found_less_true: np.ndarray) -> dict[str, Any]:
    """Where the error comes from (see the module docstring): ``xy`` the true centre less the image centre
    (N, 2) on each scored frame, ``found_less_true`` the app's centre less the true one where it found it."""
    out: dict[str, Any] = {"bias_px": None, "detection_bias_px": None, "jitter_rms_px": None, "slow_rms_px": None}
    if len(found_less_true):
        out["detection_bias_px"] = [round(float(v), 2) + 0.0 for v in found_less_true.mean(axis=0)]
    if len(xy) == 0:
        return out
    bias = xy.mean(axis=0)
    out["bias_px"] = [round(float(v), 2) + 0.0 for v in bias]
    k = JITTER_WINDOW_FRAMES
    if len(xy) > 2 * k:
        kernel = np.ones(k) / k
        smooth = np.stack([np.convolve(xy[:, i], kernel, mode="valid") for i in range(2)], axis=1)
        centre = xy[k // 2: k // 2 + len(smooth)]
        out["jitter_rms_px"] = round(float(np.sqrt(np.mean(np.sum((centre - smooth) ** 2, axis=1)))), 2)
        out["slow_rms_px"] = round(float(np.sqrt(np.mean(np.sum((smooth - bias) ** 2, axis=1)))), 2)
    return out


# Shifts tried when fitting how late the servos follow their commands (seconds).
LAG_SHIFTS_S = np.arange(0.0, 0.2005, 0.001)


def servo_lags_ms(commands: list[tuple[float, dict[int, int]]], arm: list[tuple[float, np.ndarray]],
                  since: float) -> dict[str, float] | None:
    """Per arm servo (id as text) that moved: the shift (ms) by which a line through its commands, shifted
    later, best matches its true positions at the frames from ``since`` (after removing the mean difference,
    which a realism level's servo offsets put there). None without commands."""
    if len(commands) < 3 or not arm:
        return None
    times = np.array([c[0] for c in commands])
    frames = [(t, p) for t, p in arm if t >= since]
    if len(frames) < 10:
        return None
    ft = np.array([f[0] for f in frames])
    out: dict[str, float] = {}
    for i in range(len(frames[0][1])):
        sid = i + 1
        if not all(sid in c[1] for c in commands):
            continue
        cmd = np.array([c[1][sid] for c in commands], dtype=float)
        true = np.array([f[1][i] for f in frames])
        if np.ptp(true) < 3.0:  # barely moved: no lag to see
            continue
        best, best_err = 0.0, math.inf
        for d in LAG_SHIFTS_S:
            diff = true - np.interp(ft - d, times, cmd)
            err = float(np.std(diff))
            if err < best_err - 1e-12:
                best, best_err = float(d), err
        out[str(sid)] = round(best * 1e3, 1)
    return out or None


def main(args: argparse.Namespace) -> int:
    result = evaluate(args.app, path=args.path, speed=args.speed, radius=args.radius, duration=args.duration,
                      settle=args.settle, seed=args.seed, app_args=args.app_args, video=args.video,
                      profile=args.profile, realism=args.realism)
    print_figures(result, args.json)
    return 0
