"""Scripted paths for the simulator's moving-target carrier, and the driver that moves it each step.

A path is a pure function of simulated time: :meth:`CarrierPath.pose` gives the carrier's pose at ``t``
(seconds since the path started). Kinds, each at a constant speed along the path while it moves:

- ``circle``: a circle of ``size`` radius;
- ``figure8``: a figure-eight (a lemniscate of Gerono) ``2 size`` across along y and ``size`` deep along x;
- ``random_walk``: a seeded, smoothly turning walk that stays inside a disc of ``size`` radius;
- ``stop_and_go``: the circle, moving for ``go_s`` then standing still for ``stop_s``, again and again.

Every path lies in a plane centred on ``centre``: ``plane="table"`` (the default) is table-parallel, the
carrier sliding over the table under the camera (blocks and tag blocks); ``plane="upright"`` is the
vertical plane facing the arm (world y across, z up: the face billboard in front of the arm). The path's
first coordinate runs along world x (table) or y (upright), its second along y (table) or z (upright).
:func:`tracking_plane_centre` finds a table path's centre: where the camera's optical axis meets the plane
of height ``z`` from a pose of the arm (by default the tracking start pose, the home pose).

:class:`CarrierDriver` moves the Workcell's carrier along a path; give it the Workcell (anything with
``set_carrier_pose(position, yaw_deg)``) and call :meth:`CarrierDriver.update` with the sim time each step,
or wrap the world's camera in :class:`DrivenCamera`, which does so before every frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from armsight.errors import ConfigError
from armsight.robot.kinematics import camera_pose_pulses
from armsight.robot.profile import RobotProfile

PATH_KINDS = ("circle", "figure8", "random_walk", "stop_and_go")
PLANES = ("table", "upright")


def tracking_plane_centre(z: float, pulses: tuple[int, ...] | None = None,
                          *, profile: RobotProfile) -> np.ndarray:
    """Where the camera's optical axis meets the table-parallel plane at height ``z`` (metres), seen from
    ``pulses`` (the tracking start pose, i.e. the home pose, when None)."""
    T = camera_pose_pulses(profile.poses.home if pulses is None else pulses, profile)
    origin, axis = T[:3, 3], T[:3, 2]
    if axis[2] > -1e-6:
        raise ConfigError("the camera does not look down toward the plane", key="pulses", value=pulses)
    s = (z - origin[2]) / axis[2]
    if s <= 0:
        raise ConfigError("the plane is not in front of the camera", key="z", value=z)
    return origin + s * axis


@dataclass(frozen=True)
class CarrierPose:
    position: np.ndarray  # (3,) metres, world frame
    yaw_deg: float


@dataclass(frozen=True)
class PathSpec:
    kind: str = "circle"
    speed: float = 0.05  # m/s along the path while moving
    size: float = 0.04  # m: circle radius, figure-eight half width, random-walk disc radius
    centre: tuple[float, float, float] = (0.2, 0.0, 0.0)
    yaw_deg: float = 0.0  # the carrier's heading (fixed; the paths translate it)
    seed: int = 0  # random walk only
    go_s: float = 2.0  # stop-and-go only
    stop_s: float = 1.0  # stop-and-go only
    phase_deg: float = 0.0  # where on a closed path it starts
    plane: str = "table"  # "table": over the table (x, y); "upright": facing the arm (y, z)

    def __post_init__(self) -> None:
        if self.plane not in PLANES:
            raise ConfigError(f"unknown plane; use one of {', '.join(PLANES)}", key="plane", value=self.plane)
        if self.kind not in PATH_KINDS:
            raise ConfigError(f"unknown path; use one of {', '.join(PATH_KINDS)}", key="path", value=self.kind)
        if not (self.speed >= 0 and math.isfinite(self.speed)):
            raise ConfigError("speed must be >= 0 m/s", key="speed", value=self.speed)
        if not self.size > 0:
            raise ConfigError("size must be > 0 m", key="size", value=self.size)
        if self.kind == "stop_and_go" and not (self.go_s > 0 and self.stop_s >= 0):
            raise ConfigError("go_s must be > 0 and stop_s >= 0", key="go_s/stop_s", value=(self.go_s, self.stop_s))


class _ArcLengthCurve:
    """A closed planar curve c(u), u in [0, 1), walked by arc length (so at a constant speed)."""

    def __init__(self, curve: Callable[[np.ndarray], np.ndarray], samples: int = 4096) -> None:
        u = np.linspace(0.0, 1.0, samples + 1)
        pts = curve(u)  # (samples + 1, 2)
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        self._s = np.concatenate([[0.0], np.cumsum(seg)])
        self._u = u
        self._curve = curve
        self.length = float(self._s[-1])

    def at(self, s: float) -> np.ndarray:
        s = s % self.length
        u = float(np.interp(s, self._s, self._u))
        return self._curve(np.array([u]))[0]


class _RandomWalk:
    """A seeded walk at unit speed in arc length: the heading turns smoothly at random, and is steered
    back toward the centre when the walk nears the disc's edge. Extended on demand, deterministically."""

    STEP = 0.002  # m between samples

    def __init__(self, radius: float, seed: int) -> None:
        self.radius = radius
        self._rng = np.random.default_rng(seed)
        self._pts = [np.zeros(2)]
        self._heading = float(self._rng.uniform(-math.pi, math.pi))
        self._turn_rate = 0.0  # rad per metre

    def _extend(self, n: int) -> None:
        for _ in range(n):
            p = self._pts[-1]
            # a smoothly varying turn rate (Ornstein-Uhlenbeck in arc length)
            self._turn_rate += -0.2 * self._turn_rate + self._rng.normal(0.0, 6.0)
            heading = self._heading + self._turn_rate * self.STEP
            r = float(np.linalg.norm(p))
            if r > 0.7 * self.radius:
                # blend the heading toward the centre, harder the nearer the edge
                inward = math.atan2(-p[1], -p[0])
                w = min(1.0, (r - 0.7 * self.radius) / (0.3 * self.radius))
                d = (inward - heading + math.pi) % (2 * math.pi) - math.pi
                heading += 0.25 * w * d
            self._heading = heading
            q = p + self.STEP * np.array([math.cos(heading), math.sin(heading)])
            n_q = float(np.linalg.norm(q))
            if n_q > self.radius:  # never leave the disc
                q *= self.radius / n_q
            self._pts.append(q)

    def at(self, s: float) -> np.ndarray:
        k = s / self.STEP
        i = int(k)
        if i + 2 > len(self._pts):
            self._extend(i + 2 - len(self._pts) + 256)
        f = k - i
        return (1 - f) * self._pts[i] + f * self._pts[i + 1]


@dataclass
class CarrierPath:
    """The pose of the carrier as a function of time along a :class:`PathSpec`."""

    spec: PathSpec
    _walk: object = field(init=False, repr=False)

    def __post_init__(self) -> None:
        r, ph = self.spec.size, math.radians(self.spec.phase_deg)
        if self.spec.kind in ("circle", "stop_and_go"):
            def circle(u: np.ndarray) -> np.ndarray:
                a = 2 * math.pi * u + ph
                return np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)
            self._walk = _ArcLengthCurve(circle)
        elif self.spec.kind == "figure8":
            def eight(u: np.ndarray) -> np.ndarray:
                a = 2 * math.pi * u + ph
                # Gerono: y = r sin a (across the view), x = (r/2) sin 2a (toward / away from the camera)
                return np.stack([0.5 * r * np.sin(2 * a), r * np.sin(a)], axis=-1)
            self._walk = _ArcLengthCurve(eight)
        else:
            self._walk = _RandomWalk(r, self.spec.seed)

    def distance(self, t: float) -> float:
        """Arc length travelled by time t (seconds)."""
        t = max(0.0, float(t))
        sp = self.spec
        if sp.kind != "stop_and_go":
            return sp.speed * t
        period = sp.go_s + sp.stop_s
        n, rem = divmod(t, period)
        return sp.speed * (n * sp.go_s + min(rem, sp.go_s))

    def offset(self, t: float) -> np.ndarray:
        """The offset from the centre at time t in the plane's two axes ((x, y) or (y, z))."""
        return self._walk.at(self.distance(t))

    def lap(self, n: int = 120) -> np.ndarray:
        """(n + 1, 2) offsets from the centre along one lap of a closed path (a random walk: its first metre),
        by arc length: the path's shape whatever its speed."""
        length = float(getattr(self._walk, "length", 1.0))
        return np.array([self._walk.at(length * i / n) for i in range(n + 1)])  # type: ignore[attr-defined]

    def pose(self, t: float) -> CarrierPose:
        a, b = self.offset(t)
        c = np.array(self.spec.centre, dtype=float)
        if self.spec.plane == "table":
            c[0] += a
            c[1] += b
        else:
            c[1] += a
            c[2] += b
        return CarrierPose(position=c, yaw_deg=self.spec.yaw_deg)

    def moving(self, t: float) -> bool:
        sp = self.spec
        if sp.speed == 0:
            return False
        if sp.kind != "stop_and_go":
            return True
        return (max(0.0, t) % (sp.go_s + sp.stop_s)) < sp.go_s


class CarrierDriver:
    """Moves the Workcell's carrier along a path. ``update(t)`` sets the pose for sim time ``t``.

    The path's clock starts at ``t0``; when None, at the first update (``autostart``) or at ``start(t)``
    (until then the carrier waits at the path's start)."""

    def __init__(self, workcell, path: CarrierPath, t0: float | None = None, autostart: bool = True) -> None:
        if not hasattr(workcell, "set_carrier_pose"):
            raise ConfigError("this workcell has no moving-target carrier (scenario.moving_target)",
                              key="workcell", value=type(workcell).__name__)
        self.workcell = workcell
        self.path = path
        self.t0 = t0
        self.autostart = autostart
        self.last: CarrierPose | None = None

    def start(self, t: float) -> None:
        self.t0 = float(t)

    def path_time(self, t: float) -> float:
        return 0.0 if self.t0 is None else float(t) - self.t0

    def update(self, t: float) -> CarrierPose:
        if self.t0 is None and self.autostart:
            self.t0 = float(t)
        pose = self.path.pose(self.path_time(t))
        self.workcell.set_carrier_pose(pose.position, pose.yaw_deg)
        self.last = pose
        return pose


class DrivenCamera:
    """A camera source that moves the carrier to its pose at the current sim time before each frame, so
    every frame shows the target where the path has it. Wrap the world's camera with it."""

    def __init__(self, inner, driver: CarrierDriver, clock) -> None:
        self.inner = inner
        self.driver = driver
        self.clock = clock

    def read(self):
        self.driver.update(self.clock.now())
        return self.inner.read()

    def close(self) -> None:
        self.inner.close()

    def __getattr__(self, name: str):
        return getattr(self.inner, name)
