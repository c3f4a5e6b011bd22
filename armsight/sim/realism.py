"""How far the simulated robot, camera and scene stray from the nominal model: the ``--realism`` levels.

``nominal`` is the model exactly (the simulator as it always was). ``realistic`` and ``harsh`` draw, from the
scene's seed, the errors a real JetArm has: servo zero offsets, deadband and read-back noise; link lengths and a
camera mount that differ from the profile; a camera whose intrinsics differ from the shipped camera_info, with
lens distortion; and a scene that looks like a room (light level and colour, a moving shadow, real block shades,
a textured table, distractor objects). The apps keep the nominal profile and camera_info, as on a real arm; the
drawn (true) values stay here for ground truth and for scoring calibrations.

API: ``ErrorModel.draw(level, seed) -> Errors`` with ``.robot`` (:class:`RobotErrors`), ``.camera``
(:class:`CameraErrors`) and ``.look`` (:class:`SceneLook`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from armsight.errors import ConfigError
from armsight.robot.profile import RobotProfile

RealismLevel = Literal["nominal", "realistic", "harsh"]
REALISM_LEVELS: tuple[str, ...] = ("nominal", "realistic", "harsh")


@dataclass(frozen=True)
class Ranges:
    """A level's ranges; each error is drawn uniformly within +-value (or within the (lo, hi) pair)."""

    servo_offset_pulses: float
    deadband_pulses: float
    read_noise_pulses: float  # standard deviation of a position read
    link_m: float
    mount_m: float
    mount_deg: float
    focal_frac: float
    principal_px: float
    distortion_frac: float  # of each of the USB camera's distortion coefficients
    light_intensity: tuple[float, float]
    colour_temp_k: tuple[float, float]
    shadow_darkness: tuple[float, float]  # fraction of the light the moving shadow takes away
    shade_spread: float  # block shades: brightness +- and per-channel tint +- (0..1 rgb)
    distractors: int


LEVEL_RANGES: dict[str, Ranges] = {
    "realistic": Ranges(servo_offset_pulses=12, deadband_pulses=1, read_noise_pulses=0.5, link_m=0.001,
                        mount_m=0.003, mount_deg=2.0, focal_frac=0.03, principal_px=6.0, distortion_frac=0.1,
                        light_intensity=(0.6, 1.4), colour_temp_k=(4000.0, 6500.0), shadow_darkness=(0.25, 0.45),
                        shade_spread=0.16, distractors=3),
    "harsh": Ranges(servo_offset_pulses=25, deadband_pulses=2, read_noise_pulses=1.0, link_m=0.002,
                    mount_m=0.006, mount_deg=4.0, focal_frac=0.05, principal_px=10.0, distortion_frac=0.2,
                    light_intensity=(0.45, 1.6), colour_temp_k=(3200.0, 7500.0), shadow_darkness=(0.35, 0.6),
                    shade_spread=0.22, distractors=4),
}


def check_level(level: str) -> str:
    if level not in REALISM_LEVELS:
        raise ConfigError(f"unknown realism level; use one of {', '.join(REALISM_LEVELS)}", key="--realism",
                          value=level)
    return level


def add_realism_argument(parser) -> None:
    """``--realism nominal|realistic|harsh`` for every command that opens a simulated world."""
    parser.add_argument("--realism", choices=REALISM_LEVELS, default="nominal",
                        help="how far the simulated arm, camera and scene stray from the model (default nominal)")


def _rot(axis_angle: np.ndarray) -> np.ndarray:
    theta = float(np.linalg.norm(axis_angle))
    if theta < 1e-15:
        return np.eye(3)
    k = axis_angle / theta
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(theta) * Kx + (1 - math.cos(theta)) * Kx @ Kx


@dataclass(frozen=True)
class RobotErrors:
    """The simulated arm's departures from its profile."""

    servo_offsets: dict[int, int] = field(default_factory=dict)  # pulses per arm servo id (commanded p acts as p+o)
    deadband_pulses: float = 0.0  # a move stops anywhere within +- this of its target
    read_noise_pulses: float = 0.0
    link_deltas: dict[str, float] = field(default_factory=dict)  # metres added to Links fields
    T_mount_error: np.ndarray = field(default_factory=lambda: np.eye(4))  # T_tool_cam_true = T_tool_cam @ this

    @property
    def is_exact(self) -> bool:
        return (not any(self.servo_offsets.values()) and self.deadband_pulses == 0 and self.read_noise_pulses == 0
                and not any(self.link_deltas.values()) and np.array_equal(self.T_mount_error, np.eye(4)))

    def true_profile(self, profile: RobotProfile) -> RobotProfile:
        """The arm as it really is: the profile with these link lengths and camera mount (servo offsets are the
        bus's, not the profile's)."""
        if not any(self.link_deltas.values()) and np.array_equal(self.T_mount_error, np.eye(4)):
            return profile
        L = profile.links
        links = replace(L, **{k: getattr(L, k) + v for k, v in self.link_deltas.items()})
        return replace(profile, links=links, T_tool_cam=np.asarray(profile.T_tool_cam, float) @ self.T_mount_error)


@dataclass(frozen=True)
class CameraErrors:
    """The real camera's intrinsics and lens, against the shipped camera_info (K_nominal, D_nominal)."""

    focal_scale: tuple[float, float] = (1.0, 1.0)
    principal_shift_px: tuple[float, float] = (0.0, 0.0)
    distortion_scale: float = 1.0
    distorted: bool = False  # the real camera's frames carry lens distortion

    def K_true(self, K_nominal: np.ndarray) -> np.ndarray:
        K = np.asarray(K_nominal, float).copy()
        K[0, 0] *= self.focal_scale[0]
        K[1, 1] *= self.focal_scale[1]
        K[0, 2] += self.principal_shift_px[0]
        K[1, 2] += self.principal_shift_px[1]
        return K

    def D_true(self, D_nominal: np.ndarray) -> np.ndarray:
        return np.asarray(D_nominal, float) * self.distortion_scale


@dataclass(frozen=True)
class SceneLook:
    """How the scene looks: light level and colour, the moving shadow, block shades, table and distractors."""

    light_intensity: float = 1.0  # multiplies the key light and the ambient
    colour_temp_k: float = 6500.0
    light_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)  # the light's colour at that temperature
    shadow: ShadowPath | None = None
    shade_spread: float = 0.0  # 0: shades clipped to the vendor thresholds (the nominal behaviour)
    textured_table: bool = False
    distractors: tuple[Distractor, ...] = ()


@dataclass(frozen=True)
class ShadowPath:
    """A soft-edged band of shadow on the table (as of a person's arm or a lamp post between the light and the
    table) sweeping across the work area: centre line through (x0, y0) + velocity * t, at angle ``angle_deg``."""

    x0: float
    y0: float
    vx: float  # m/s
    vy: float
    angle_deg: float
    half_width: float  # m
    softness: float  # m, the penumbra's width
    darkness: float  # fraction of the light taken away inside the band

    def factor(self, x: np.ndarray, y: np.ndarray, t: float) -> np.ndarray:
        """Light left at table points (x, y) at time t: 1 outside the band, 1 - darkness inside."""
        a = math.radians(self.angle_deg)
        cx, cy = self.x0 + self.vx * t, self.y0 + self.vy * t
        # Sweep back and forth over 0.2 m so the shadow never leaves the work area for good.
        d = np.abs((x - cx) * -math.sin(a) + (y - cy) * math.cos(a))
        s = np.clip((d - self.half_width) / self.softness + 0.5, 0.0, 1.0)
        inside = 1.0 - s * s * (3 - 2 * s)
        return 1.0 - self.darkness * inside


@dataclass(frozen=True)
class Distractor:
    """A thing on the table that is not a block: ``kind`` cylinder, sphere or sheet."""

    name: str
    kind: str
    rgb: tuple[float, float, float]
    position: tuple[float, float, float]
    size: tuple[float, ...]  # MJCF size of the geom
    yaw_deg: float = 0.0


@dataclass(frozen=True)
class Errors:
    level: str = "nominal"
    seed: int = 0
    robot: RobotErrors = field(default_factory=RobotErrors)
    camera: CameraErrors = field(default_factory=CameraErrors)
    look: SceneLook = field(default_factory=SceneLook)

    @property
    def nominal(self) -> bool:
        return self.level == "nominal"

    def as_dict(self) -> dict:
        """The true errors, for scene.json (rounded so the file repeats byte for byte)."""
        r, c, lk = self.robot, self.camera, self.look
        return {
            "level": self.level,
            "servo_offsets": {str(k): v for k, v in r.servo_offsets.items()},
            "deadband_pulses": r.deadband_pulses,
            "read_noise_pulses": r.read_noise_pulses,
            "link_deltas_m": {k: round(v, 9) for k, v in r.link_deltas.items()},
            "T_mount_error": np.round(r.T_mount_error, 9).tolist(),
            "focal_scale": [round(v, 9) for v in c.focal_scale],
            "principal_shift_px": [round(v, 6) for v in c.principal_shift_px],
            "distortion_scale": round(c.distortion_scale, 9),
            "light_intensity": round(lk.light_intensity, 6),
            "colour_temp_k": round(lk.colour_temp_k, 1),
            "distractors": [d.name for d in lk.distractors],
        }


# Blackbody colour (linear rgb, green = 1) at a few temperatures, from the CIE daylight locus; interpolated.
_TEMPS_K = (3000.0, 4000.0, 5000.0, 6500.0, 8000.0)
_TEMP_RGB = ((1.0, 0.70, 0.42), (1.0, 0.81, 0.62), (1.0, 0.89, 0.80), (1.0, 1.0, 1.0), (0.90, 0.94, 1.05))


def light_rgb(temp_k: float) -> tuple[float, float, float]:
    """A light's colour at this temperature, scaled so its mean channel is 1 (6500 K is white)."""
    rgb = np.array([np.interp(temp_k, _TEMPS_K, [c[i] for c in _TEMP_RGB]) for i in range(3)])
    rgb /= rgb.mean()
    return tuple(float(v) for v in rgb)


# Distractors: not blocks (other colours and shapes), on the table outside the white work area, away from the
# place zones and the arm's paths, so they never block sorting.
_DISTRACTOR_SPOTS = ((0.285, 0.06), (0.28, -0.075), (0.165, -0.125), (0.28, 0.14))
_DISTRACTOR_KINDS = (("cylinder", (0.85, 0.75, 0.10), (0.015, 0.02)),   # a yellow cylinder
                     ("sphere", (0.50, 0.50, 0.52), (0.016,)),          # a grey sphere
                     ("sheet", (0.97, 0.96, 0.93), (0.03, 0.022, 0.0004)),  # a flat sheet of paper
                     ("cylinder", (0.55, 0.25, 0.55), (0.012, 0.03)))   # a purple pen holder


class ErrorModel:
    """Draws a level's errors from a seed (the same seed, the same errors)."""

    @staticmethod
    def draw(level: str, seed: int, arm_seed: int | None = None) -> Errors:
        """The errors of ``seed``'s scene; with ``arm_seed``, its arm and camera are ``arm_seed``'s instead."""
        check_level(level)
        if level == "nominal":
            return Errors(level=level, seed=seed)
        if arm_seed is not None and int(arm_seed) != int(seed):
            arm = ErrorModel.draw(level, arm_seed)
            return replace(ErrorModel.draw(level, seed), robot=arm.robot, camera=arm.camera)
        r = LEVEL_RANGES[level]
        rng = np.random.default_rng([int(seed), 14])

        def u(half: float, n: int | None = None):
            return rng.uniform(-half, half, size=n)

        offsets = {sid: int(round(v)) for sid, v in zip((1, 2, 3, 4, 5), u(r.servo_offset_pulses, 5), strict=True)}
        links = {k: float(v) for k, v in zip(("link1", "link2", "link3"), u(r.link_m, 3), strict=True)}
        T = np.eye(4)
        T[:3, :3] = _rot(np.radians(u(r.mount_deg, 3)) / math.sqrt(3))
        T[:3, 3] = u(r.mount_m, 3) / math.sqrt(3)
        robot = RobotErrors(servo_offsets=offsets, deadband_pulses=r.deadband_pulses,
                            read_noise_pulses=r.read_noise_pulses, link_deltas=links, T_mount_error=T)
        f = 1.0 + u(r.focal_frac)
        camera = CameraErrors(focal_scale=(float(f), float(f * (1.0 + u(0.002)))),
                              principal_shift_px=(float(u(r.principal_px)), float(u(r.principal_px))),
                              distortion_scale=float(1.0 + u(r.distortion_frac)), distorted=True)
        temp = float(rng.uniform(*r.colour_temp_k))
        a = float(rng.uniform(0.0, 180.0))
        speed = float(rng.uniform(0.005, 0.02))
        shadow = ShadowPath(x0=float(rng.uniform(0.10, 0.22)), y0=float(rng.uniform(-0.04, 0.08)),
                            vx=speed * -math.sin(math.radians(a)), vy=speed * math.cos(math.radians(a)),
                            angle_deg=a, half_width=float(rng.uniform(0.015, 0.04)),
                            softness=float(rng.uniform(0.008, 0.02)), darkness=float(rng.uniform(*r.shadow_darkness)))
        kinds = rng.permutation(len(_DISTRACTOR_KINDS))[: r.distractors]
        spots = rng.permutation(len(_DISTRACTOR_SPOTS))
        distractors = []
        for i, (k, s) in enumerate(zip(kinds, spots, strict=False)):
            kind, rgb, size = _DISTRACTOR_KINDS[int(k)]
            x, y = _DISTRACTOR_SPOTS[int(s)]
            z = size[-1] if kind != "sphere" else size[0]
            distractors.append(Distractor(name=f"distractor{i}_{kind}", kind=kind, rgb=rgb,
                                          position=(x + float(u(0.01)), y + float(u(0.01)), z),
                                          size=size, yaw_deg=float(rng.uniform(-90, 90))))
        look = SceneLook(light_intensity=float(rng.uniform(*r.light_intensity)), colour_temp_k=temp,
                         light_rgb=light_rgb(temp), shadow=shadow, shade_spread=r.shade_spread,
                         textured_table=True, distractors=tuple(distractors))
        return Errors(level=level, seed=seed, robot=robot, camera=camera, look=look)
