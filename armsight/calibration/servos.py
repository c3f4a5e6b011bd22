"""Servo zero offsets from the calibration tag seen at several arm poses: least squares over the kinematic chain.

A servo whose zero is off by ``o`` pulses stands at ``p + o`` when told ``p`` and reports ``p`` back. Seen
through the wrist camera, the offsets move the camera: at pose i (pulses read back ``r_i``) the camera sits at
``FK(r_i + o) @ T_tool_cam``, and the tag (laid at its known place on the sheet) projects to its corners.
The offsets of servos 1..4 and the camera mount (6 numbers) are fitted together to the corners of every pose
(Levenberg-Marquardt, numeric Jacobian, in pixels), from zero offsets and the profile's mount.

Servo 5 (the wrist roll) turns the camera about the tool's x axis just as a mount rolled about that axis
would: ``R_x(t5 + o5) X = R_x(t5) (R_x(o5) X)`` for every pose, so no view can tell the two apart. Its offset
is fitted as 0 and the roll goes into the fitted mount; :attr:`ServoOffsetFit.unobservable` says so. Then
(:func:`roll_into_servo5`, the default of :func:`run_servo_calibration`) the roll of that mount against the
profile's is handed to servo 5 instead, on the prior that the mount is square and the servo is not: a mount is
machined (its roll error about a degree), a servo's zero is wherever its horn was pressed on (a few degrees),
and the gripper's yaw follows servo 5 alone, so a roll left in the mount turns every grasp by it (enough for a
finger to meet the neighbour of a touching pair). The camera's pose is the same either way.

Deviation values: what the board adds to every commanded pulse so that the servo lands where it is told, the
vendor's servo deviation (same unit, pulses of 0.24 degrees), is ``-o`` rounded to whole pulses.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from armsight.calibration.extrinsics import DEFAULT_TAG_ID, DEFAULT_TAG_SIZE
from armsight.calibration.tag_views import TagView, levenberg_marquardt, observe_tag_views, rms_px, se3_exp
from armsight.errors import ArmsightError
from armsight.geometry.camera_model import CameraModel
from armsight.geometry.table_mapping import world_to_pixel
from armsight.geometry.transforms import transform_points
from armsight.robot.collision import NONE, collision_codes
from armsight.robot.kinematics import fk_T_world_tool
from armsight.robot.profile import RobotProfile
from armsight.vision.apriltags import tag_object_points

FITTED_SERVOS = (1, 2, 3, 4)
# Link lengths fitted with them (a link a millimetre off otherwise leaks into the offsets); link3 and tool run
# along the tool's x axis like the mount's translation, so only the mount takes that.
FITTED_LINKS = ("base_height", "link1", "link2")  # servo 5's offset is the mount's roll (module docstring)
# The poses: the observation pose and offsets from it drawn (seeded, so always the same list) within these spans
# (pulses of servos 1..5), keeping the first POSES that are inside the limits, clear of the table, the base and
# the arm, and see the whole tag well inside the image. Wide spans matter: shoulder, elbow and wrist offsets
# differ from a shifted mount only through poses far apart (a dozen poses near the observation pose leave
# about 2 pulses of confusion between them; these, a tenth of a pulse).
POSE_SPANS = (150, 150, 150, 150, 200)
POSES = 30
_CANDIDATES = 3000
_POSES_CACHE: dict[tuple, tuple[tuple[int, ...], ...]] = {}


@dataclass
class ServoOffsetFit:
    offsets: dict[int, float]  # zero offset per arm servo id, pulses (commanded p acts as p + offset)
    T_tool_cam: np.ndarray  # the mount fitted with them
    residual_px: float  # RMS of the corners after the fit
    residual_before_px: float  # with zero offsets and the profile's mount
    per_view_px: list[float]
    views: int
    unobservable: list[int] = field(default_factory=lambda: [5])
    roll_in_servo5: bool = False  # servo 5's offset is the mount's roll (roll_into_servo5), not fitted
    link_deltas_m: dict[str, float] = field(default_factory=dict)  # fitted link lengths minus the profile's

    @property
    def deviations(self) -> dict[int, int]:
        """What the board adds to every commanded pulse (the vendor's deviation): -offset in whole pulses."""
        return {sid: -int(round(v)) for sid, v in self.offsets.items()}


def tag_corners_world(T_world_tag: np.ndarray, tag_size: float) -> np.ndarray:
    return transform_points(T_world_tag, tag_object_points(tag_size))


def project_views(offsets: np.ndarray, T_tool_cam: np.ndarray, pulses: np.ndarray, corners_world: np.ndarray,
                  camera: CameraModel, profile: RobotProfile) -> np.ndarray:
    """Corner pixels (N, 4, 2) of the tag at poses ``pulses`` (N, 5) with servo ``offsets`` (5,) and the mount."""
    angles = profile.angles_deg(np.asarray(pulses, dtype=float) + np.asarray(offsets, dtype=float))
    T_wt = fk_T_world_tool(angles, profile)
    return np.array([world_to_pixel(corners_world, camera, T @ T_tool_cam) for T in T_wt])


def solve_servo_offsets(views: list[TagView], camera: CameraModel, profile: RobotProfile, T_world_tag: np.ndarray,
                        tag_size: float = DEFAULT_TAG_SIZE, iterations: int = 50,
                        fit_links: bool = True) -> ServoOffsetFit:
    """The zero offsets of servos 1..4 and the mount that best explain the tag's corners at every view."""
    n_fit = len(FITTED_SERVOS)
    if len(views) < 6:
        raise ArmsightError(f"servo offsets need at least 6 poses that see the tag; got {len(views)}")
    pulses = np.array([v.pulses for v in views], dtype=float)
    observed = np.array([v.corners for v in views], dtype=float).reshape(-1)
    corners_world = tag_corners_world(T_world_tag, tag_size)
    X0 = np.asarray(profile.T_tool_cam, dtype=float)
    idx = [profile.arm_servo_ids.index(s) for s in FITTED_SERVOS]

    L = profile.links
    n_links = len(FITTED_LINKS) if fit_links else 0

    def unpack(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, RobotProfile]:
        o = np.zeros(len(profile.arm_servo_ids))
        o[idx] = x[:n_fit]
        prof = profile
        if n_links:
            prof = replace(profile, links=replace(L, **{k: getattr(L, k) + float(d) for k, d in
                                                        zip(FITTED_LINKS, x[n_fit + 6:], strict=True)}))
        return o, X0 @ se3_exp(x[n_fit:n_fit + 6]), prof

    def residual(x: np.ndarray) -> np.ndarray:
        o, X, prof = unpack(x)
        return project_views(o, X, pulses, corners_world, camera, prof).reshape(-1) - observed

    # Steps: a thousandth of a pulse for the offsets, 1e-6 rad / m for the mount and the links.
    h = np.array([1e-3] * n_fit + [1e-6] * (6 + n_links))
    x, r, before = levenberg_marquardt(residual, np.zeros(n_fit + 6 + n_links), h, iterations)
    o, X, prof = unpack(x)
    per_view = [rms_px(e) for e in r.reshape(len(views), -1)]
    return ServoOffsetFit(offsets={sid: float(o[i]) for i, sid in enumerate(profile.arm_servo_ids)}, T_tool_cam=X,
                          residual_px=rms_px(r), residual_before_px=rms_px(before), per_view_px=per_view,
                          views=len(views),
                          link_deltas_m={k: float(getattr(prof.links, k) - getattr(L, k)) for k in FITTED_LINKS})


def roll_into_servo5(fit: ServoOffsetFit, profile: RobotProfile) -> ServoOffsetFit:
    """The fitted mount's roll about servo 5's axis (against the profile's mount) moved into servo 5's offset
    (module docstring): T_world_tool(p5 + o) = T_world_tool(p5) R(o) about that axis, so the mount becomes
    R(o)^-1 X and every camera pose stays as fitted."""
    obs = np.asarray(profile.poses.observation, dtype=float)
    step = np.zeros(len(obs))
    step[profile.arm_servo_ids.index(5)] = 1.0
    T0, T1 = fk_T_world_tool(profile.angles_deg(np.array([obs, obs + step])), profile)
    per_pulse = cv2.Rodrigues((np.linalg.inv(T0) @ T1)[:3, :3])[0].ravel()  # rotation vector of one pulse
    R_roll = fit.T_tool_cam[:3, :3] @ np.asarray(profile.T_tool_cam, dtype=float)[:3, :3].T
    v = cv2.Rodrigues(R_roll)[0].ravel()
    o5 = float(v @ per_pulse / (per_pulse @ per_pulse))
    R = np.eye(4)
    R[:3, :3] = cv2.Rodrigues(-o5 * per_pulse.reshape(3, 1))[0]
    offsets = {**fit.offsets, 5: o5}
    return replace(fit, offsets=offsets, T_tool_cam=R @ fit.T_tool_cam, roll_in_servo5=True)


def servo_poses(profile: RobotProfile, camera: CameraModel, tag_size: float = DEFAULT_TAG_SIZE,
                count: int = POSES) -> list[tuple[int, ...]]:
    """The observation pose and up to ``count - 1`` poses around it (:data:`POSE_SPANS`); the same arm and camera
    give the same list, worked out once (a few thousand candidates checked against the image and collisions)."""
    from armsight.calibration.hand_eye import hand_eye_poses

    key = (profile.name, camera.K.tobytes(), camera.D.tobytes(), camera.width, camera.height, tag_size, count)
    if key in _POSES_CACHE:
        return list(_POSES_CACHE[key])

    rng = np.random.default_rng(0)
    span = np.asarray(POSE_SPANS, dtype=float)
    offsets = [(0,) * len(span)] + [tuple(int(v) for v in np.round(rng.uniform(-1.0, 1.0, len(span)) * span))
                                    for _ in range(_CANDIDATES)]
    seen = hand_eye_poses(profile, offsets=offsets, tag_size=tag_size, margin_px=60.0, camera=camera)
    clear = [p for p in seen if collision_codes(profile.angles_deg(p), profile) == NONE]
    _POSES_CACHE[key] = tuple(clear[:count])
    return clear[:count]


@dataclass
class CalibratedKinematics:
    """What a servo_offsets.yaml says about the arm beyond the deviations the bus applies: the fitted link
    lengths, and what is left of each offset once the whole-pulse deviation has taken its share (the
    fraction a read-back still misses, pulses per arm servo)."""

    profile: RobotProfile  # the profile with the fitted link lengths
    residual_offsets: np.ndarray  # (5,) pulses: estimate + deviation

    def expected_pulses(self, commanded) -> np.ndarray:
        """Where the servos stand, on average over visits, when told ``commanded`` (a servo stops anywhere in its
        deadband, evenly about the target): the pulses to put through the kinematics."""
        return np.asarray(commanded, dtype=float) + self.residual_offsets


def calibrated_kinematics(path, profile: RobotProfile) -> CalibratedKinematics:
    """:class:`CalibratedKinematics` from a servo_offsets.yaml (``estimate`` and ``link_deltas_m`` when it has
    them, as ``calibrate servos`` writes; else the profile and no residuals)."""
    from armsight.config.servo_offsets_file import read_servo_offsets
    from armsight.config.yaml_io import read_yaml

    doc = read_yaml(path)
    dev = read_servo_offsets(path)
    est = doc.get("estimate") if isinstance(doc.get("estimate"), dict) else {}
    links = doc.get("link_deltas_m") if isinstance(doc.get("link_deltas_m"), dict) else {}
    L = profile.links
    known = {k: float(v) for k, v in links.items() if hasattr(L, str(k)) and isinstance(v, int | float)}
    prof = replace(profile, links=replace(L, **{k: getattr(L, k) + v for k, v in known.items()})) if known \
        else profile
    residual = np.array([float(est[s]) + dev.get(s, 0) if s in est and isinstance(est[s], int | float) else 0.0
                         for s in profile.arm_servo_ids])
    return CalibratedKinematics(profile=prof, residual_offsets=residual)


def run_servo_calibration(world, T_world_tag: np.ndarray, camera: CameraModel | None = None,
                          tag_id: int = DEFAULT_TAG_ID, tag_size: float = DEFAULT_TAG_SIZE, frames: int = 3,
                          poses: list[tuple[int, ...]] | None = None, roll_in_servo5: bool = True
                          ) -> tuple[ServoOffsetFit, list[list[int]]]:
    """Visit the poses, find the tag's corners at each (poses where it is not seen are skipped), solve; with
    ``roll_in_servo5`` the mount's roll becomes servo 5's offset (:func:`roll_into_servo5`)."""
    camera = camera or world.camera_info
    poses = poses or servo_poses(world.profile, camera, tag_size)
    # world_to_pixel projects through the camera's lens model: the corners are compared as seen.
    views, used = observe_tag_views(world, poses, tag_id, frames)
    fit = solve_servo_offsets(views, camera, world.profile, T_world_tag, tag_size)
    return (roll_into_servo5(fit, world.profile) if roll_in_servo5 else fit), used
