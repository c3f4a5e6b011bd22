"""The tracking apps' moving target under the simulator: which scripted path for which app, in one place.

An app that follows a moving target says so in its spec (:class:`armsight.apps.base.MovingTarget`: the plane
its target moves in, its start pose, the flag that takes the target's first box); nothing here knows an app
by name. ``armsight run <tracker>`` and ``armsight eval tracking`` both take their carrier path from
:func:`target_plan`: for a ``table`` target (a block or tag block) a table-parallel path at the block-top
height, centred where the start pose's camera axis meets that plane; for an ``upright`` one (the face) a
path centred on the face billboard's home, seen from the start pose. :func:`apply_sim_defaults` fills in what
the app would otherwise need a person for (KCF's region in the first frame, projected through the simulated
wrist camera), and :func:`drive_carrier` moves the carrier with the sim clock during a run, its path clock
starting when the app starts tracking (until then it waits at the path's start, where the region was drawn).

Path kinds are the simulator's (:data:`armsight.sim.moving_target.PATH_KINDS`) plus ``still``: the carrier
stands at the path's start.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from armsight.apps import app_names, load_app
from armsight.apps.base import AppSpec, MovingTarget
from armsight.config.catalogue import default_catalogue
from armsight.errors import ConfigError
from armsight.geometry.camera_model import CameraModel
from armsight.geometry.table_mapping import world_to_pixel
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
from armsight.validate import non_negative, positive

STILL = "still"
RUN_PATHS = PATH_KINDS + (STILL,)
DEFAULT_PATH, DEFAULT_SPEED, DEFAULT_RADIUS = "circle", 0.05, 0.04


def tracking_apps() -> list[str]:
    """The apps whose spec has a moving target."""
    return [name for name in app_names() if load_app(name).moving_target is not None]


@dataclass(frozen=True)
class TargetPlan:
    app: str
    target: MovingTarget
    path: PathSpec
    start_pulses: tuple[int, ...]  # the app's tracking start pose
    target_offset: np.ndarray  # from the carrier's origin to the point the app centres, world frame
    profile: RobotProfile  # the arm whose start pose ``start_pulses`` is


def target_plan(app: AppSpec, path: str = DEFAULT_PATH, speed: float = DEFAULT_SPEED,
                radius: float = DEFAULT_RADIUS, seed: int = 0, *, profile: RobotProfile) -> TargetPlan:
    """The carrier path for ``app`` (see the module docstring); ``radius`` is the path's size."""
    target = app.moving_target
    if target is None:
        raise ConfigError(f"not a tracking app; use one of {', '.join(tracking_apps())}", key="--app",
                          value=app.name)
    if path not in RUN_PATHS:
        raise ConfigError(f"unknown path; use one of {', '.join(RUN_PATHS)}", key="--path", value=path)
    if not (speed >= 0 and math.isfinite(speed)):
        raise ConfigError("must be >= 0 m/s", key="--speed", value=speed)
    if not (radius > 0 and math.isfinite(radius)):
        raise ConfigError("must be > 0 m", key="--radius", value=radius)
    size = default_catalogue().block_size  # the tracked cube is the shipped catalogue's
    half = size / 2
    start = tuple(target.start_pulses) if target.start_pulses is not None else tuple(profile.poses.home)
    if target.plane == "table":
        # where the start view's axis meets the top face
        top = tracking_plane_centre(size, start, profile=profile)
        centre = (float(top[0]), float(top[1]), half)
        plane, target_offset = "table", np.array([0.0, 0.0, half])
    elif target.plane == "upright":
        from armsight.sim.model import FACE_HOME

        # the picture's centre, on the billboard's front (the side facing the arm, -x)
        centre, plane, target_offset = tuple(FACE_HOME), "upright", np.array([-0.002, 0.0, 0.0])
    else:
        raise ConfigError("a moving target's plane is 'table' or 'upright'", key="moving_target.plane",
                          value=target.plane)
    kind = path
    if path == STILL:
        kind, speed = DEFAULT_PATH, 0.0
    spec = PathSpec(kind=kind, speed=speed, size=radius, centre=centre, seed=seed, plane=plane)
    return TargetPlan(app=app.name, target=target, path=spec, start_pulses=start, target_offset=target_offset,
                      profile=profile)


def pixel_box(uv: np.ndarray) -> tuple[int, int, int, int]:
    """The whole-pixel box (x, y, w, h) around pixels ``uv`` (N, 2)."""
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    return int(np.floor(lo[0])), int(np.floor(lo[1])), int(np.ceil(hi[0] - lo[0])), int(np.ceil(hi[1] - lo[1]))


def sim_camera() -> CameraModel:
    """The simulated wrist camera (the world a tracking run's defaults are worked out for)."""
    from armsight.sim.workcell import wrist_camera_model

    return wrist_camera_model()


def default_roi(plan: TargetPlan, camera: CameraModel | None = None) -> tuple[int, int, int, int]:
    """The region a person would draw around the target cube in the first frame at the start pose, seen by
    ``camera`` (the simulated wrist camera unless given)."""
    half = default_catalogue().block_size / 2
    p0 = CarrierPath(plan.path).pose(0.0).position
    corners = np.array([[sx, sy, sz] for sx in (-half, half) for sy in (-half, half) for sz in (-half, half)])
    camera = camera if camera is not None else sim_camera()
    return pixel_box(world_to_pixel(p0 + corners, camera, camera_pose_pulses(plan.start_pulses, plan.profile)))


def apply_sim_defaults(plan: TargetPlan, app_args: argparse.Namespace) -> None:
    """Fill in the app flags the simulator can answer for itself: the target's first box (KCF's ``--roi``)
    when the app takes one and it was not given."""
    flag = plan.target.roi_flag
    if flag is not None and getattr(app_args, flag, None) is None:
        setattr(app_args, flag, ",".join(str(v) for v in default_roi(plan)))


def add_path_arguments(parser: Any) -> None:
    """``--path/--speed/--radius`` of ``armsight run``; None when not given (see :func:`plan_from_args`)."""
    parser.add_argument("--path", default=None, choices=RUN_PATHS,
                        help=f"the target's path (default {DEFAULT_PATH})")
    parser.add_argument("--speed", type=non_negative(), default=None,
                        help=f"m/s along the path (default {DEFAULT_SPEED})")
    parser.add_argument("--radius", type=positive(), default=None,
                        help=f"path size (circle radius), m (default {DEFAULT_RADIUS})")


def plan_from_args(app: AppSpec, args: argparse.Namespace, is_sim: bool) -> tuple[TargetPlan | None, str | None]:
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
