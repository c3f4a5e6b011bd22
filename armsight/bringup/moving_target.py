"""The tracking apps' moving target under the simulator: which scripted path for which app, in one place.

``armsight run <tracker>`` and ``armsight eval tracking`` both take their carrier path from
:func:`target_plan`: for the table trackers (colour, tag, KCF) a table-parallel path at the block-top height,
centred where the start pose's camera axis meets that plane; for ``face_tracking`` an upright path centred on
the face billboard's home, seen from the face start pose. :func:`apply_sim_defaults` fills in what the app
would otherwise need a person for (KCF's region in the first frame), and :func:`drive_carrier` moves the
carrier with the sim clock during a run, its path clock starting when the app starts tracking (until then it
waits at the path's start, where the region was drawn).

Path kinds are the simulator's (:data:`armsight.sim.moving_target.PATH_KINDS`) plus ``still``: the carrier
stands at the path's start.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from armsight.errors import ConfigError
from armsight.robot.kinematics import camera_pose_pulses
from armsight.robot.profile import RobotProfile
from armsight.sim.moving_target import (
    PATH_KINDS,
    CarrierDriver,
    CarrierPath,
    DrivenCamera,
    PathSpec,
    tracking_plane_centre,
)
from armsight.sim.scenario import BLOCK_SIZE

TABLE_APPS = ("color_tracking", "tag_tracking", "kcf_tracking")
TRACKING_APPS = TABLE_APPS + ("face_tracking",)
STILL = "still"
RUN_PATHS = PATH_KINDS + (STILL,)
DEFAULT_PATH, DEFAULT_SPEED, DEFAULT_RADIUS = "circle", 0.05, 0.04


@dataclass(frozen=True)
class TargetPlan:
    app: str
    path: PathSpec
    start_pulses: tuple[int, ...]  # the app's tracking start pose
    target_offset: np.ndarray  # from the carrier's origin to the point the app centres, world frame
    profile: RobotProfile  # the arm whose start pose ``start_pulses`` is


def target_plan(app: str, path: str = DEFAULT_PATH, speed: float = DEFAULT_SPEED, radius: float = DEFAULT_RADIUS,
                seed: int = 0, *, profile: RobotProfile) -> TargetPlan:
    """The carrier path for ``app`` (see the module docstring); ``radius`` is the path's size."""
    if app not in TRACKING_APPS:
        raise ConfigError(f"not a tracking app; use one of {', '.join(TRACKING_APPS)}", key="--app", value=app)
    if path not in RUN_PATHS:
        raise ConfigError(f"unknown path; use one of {', '.join(RUN_PATHS)}", key="--path", value=path)
    if not (speed >= 0 and math.isfinite(speed)):
        raise ConfigError("must be >= 0 m/s", key="--speed", value=speed)
    if not (radius > 0 and math.isfinite(radius)):
        raise ConfigError("must be > 0 m", key="--radius", value=radius)
    half = BLOCK_SIZE / 2
    if app in TABLE_APPS:
        start = tuple(profile.poses.home)
        # where the start view's axis meets the top face
        top = tracking_plane_centre(BLOCK_SIZE, start, profile=profile)
        centre = (float(top[0]), float(top[1]), half)
        plane, target_offset = "table", np.array([0.0, 0.0, half])
    else:
        from armsight.apps.face_tracking import FACE_START_PULSES
        from armsight.sim.model import FACE_HOME

        start = FACE_START_PULSES
        # the picture's centre, on the billboard's front (the side facing the arm, -x)
        centre, plane, target_offset = tuple(FACE_HOME), "upright", np.array([-0.002, 0.0, 0.0])
    kind = path
    if path == STILL:
        kind, speed = DEFAULT_PATH, 0.0
    spec = PathSpec(kind=kind, speed=speed, size=radius, centre=centre, seed=seed, plane=plane)
    return TargetPlan(app=app, path=spec, start_pulses=start, target_offset=target_offset, profile=profile)


def project_box(points_world: np.ndarray, T_world_cam: np.ndarray, K: np.ndarray) -> tuple[int, int, int, int]:
    """The pixel box (x, y, w, h) around the projections of ``points_world`` (N, 3)."""
    p_cam = (points_world - T_world_cam[:3, 3]) @ T_world_cam[:3, :3]
    uv = p_cam @ K.T
    uv = uv[:, :2] / uv[:, 2:3]
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    return int(np.floor(lo[0])), int(np.floor(lo[1])), int(np.ceil(hi[0] - lo[0])), int(np.ceil(hi[1] - lo[1]))


def sim_K() -> np.ndarray:
    from armsight.sim import model as mdl

    return np.array([[mdl.FX, 0.0, mdl.CX], [0.0, mdl.FY, mdl.CY], [0.0, 0.0, 1.0]])


def default_roi(plan: TargetPlan) -> tuple[int, int, int, int]:
    """The region a person would draw around the target cube in the first frame at the start pose."""
    half = BLOCK_SIZE / 2
    p0 = CarrierPath(plan.path).pose(0.0).position
    corners = np.array([[sx, sy, sz] for sx in (-half, half) for sy in (-half, half) for sz in (-half, half)])
    return project_box(p0 + corners, camera_pose_pulses(plan.start_pulses, plan.profile), sim_K())


def apply_sim_defaults(plan: TargetPlan, app_args: argparse.Namespace) -> None:
    """Fill in the app flags the simulator can answer for itself: KCF's ``--roi`` when not given."""
    if plan.app == "kcf_tracking" and getattr(app_args, "roi", None) is None:
        app_args.roi = ",".join(str(v) for v in default_roi(plan))


def add_path_arguments(parser: Any) -> None:
    """``--path/--speed/--radius`` of ``armsight run``; None when not given (see :func:`plan_from_args`)."""
    parser.add_argument("--path", default=None, choices=RUN_PATHS,
                        help=f"the target's path (default {DEFAULT_PATH})")
    parser.add_argument("--speed", type=float, default=None,
                        help=f"m/s along the path (default {DEFAULT_SPEED})")
    parser.add_argument("--radius", type=float, default=None,
                        help=f"path size (circle radius), m (default {DEFAULT_RADIUS})")


def plan_from_args(app: str, args: argparse.Namespace, is_sim: bool) -> tuple[TargetPlan | None, str | None]:
    """The plan :func:`add_path_arguments`' flags ask for under the simulator, or (None, a warning) when
    they were given for a real robot, which has no carrier to move."""
    given = {k: getattr(args, k, None) for k in ("path", "speed", "radius")}
    if not is_sim:
        flags = [f"--{k}" for k, v in given.items() if v is not None]
        return None, (f"ignoring {', '.join(flags)}: only the simulator has a target to move" if flags else None)
    plan = target_plan(app, path=given["path"] or DEFAULT_PATH,
                       speed=DEFAULT_SPEED if given["speed"] is None else given["speed"],
                       radius=DEFAULT_RADIUS if given["radius"] is None else given["radius"],
                       seed=getattr(args, "seed", 0), profile=args.profile)
    return plan, None


class _StartWhenTracking:
    """Starts the carrier's path clock on the first frame read once the app tracks (the arm at its start
    pose); an app without a ``tracking`` flag starts it at once."""

    def __init__(self, inner: Any, driver: CarrierDriver, clock: Any) -> None:
        self.inner = inner
        self.driver = driver
        self.clock = clock
        self.app: Any = None

    def read(self) -> Any:
        if self.driver.t0 is None and self.app is not None and getattr(self.app, "tracking", True):
            self.driver.start(self.clock.now())
        return self.inner.read()

    def close(self) -> None:
        self.inner.close()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def drive_carrier(world: Any, spec: Any, path: PathSpec) -> tuple[Any, CarrierDriver]:
    """Make ``world``'s camera move the carrier along ``path`` before every frame; returns the app spec to
    run instead of ``spec`` (it lets the camera see when the app starts tracking) and the driver."""
    driver = CarrierDriver(world.sim, CarrierPath(path), autostart=False)
    camera = _StartWhenTracking(DrivenCamera(world.camera, driver, world.clock), driver, world.clock)
    world.camera = camera

    def create(graph: Any, ctx: Any, settings: Any) -> Any:
        camera.app = spec.create(graph, ctx, settings)
        return camera.app

    return replace(spec, create=create), driver
