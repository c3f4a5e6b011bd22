"""Whether an arm pose hits the table, the base or the arm itself: boxes of the links from forward kinematics.

The arm's solid parts are boxes placed by the joint angles (the simulator's collision geoms are built from the
same sizes, :data:`SHAPES`): the upper arm, the elbow servo, the forearm, the wrist servo, the hand (wrist to the
gripper mount), the palm, the fingers (one box around both, open) and the camera housing. The checks, in the
order a reason is given:

- the base: a part other than the upper arm (which the shoulder joins to it) inside the base plate or the
  yaw column (vertical cylinders around the base axis);
- the table: the lowest corner of any part below the table plane;
- itself: the pairs the arm can fold into, the gripper, palm, hand and camera housing against the upper arm and
  the gripper, palm and camera housing against the forearm (parts a joint joins never count).

Parts are tested against the cylinders and each other as capsules (segments along a box's long axis, the
radius of its cross-section's corner), which errs on the side of a near miss being a collision. A held block is
not a part: between the fingers it is the grasp, not a collision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armsight.robot.kinematics import fk_T_world_tool
from armsight.robot.profile import RobotProfile

REASON_HITS_TABLE = "the arm would hit the table"
REASON_HITS_BASE = "the arm would hit its base"
REASON_HITS_ITSELF = "the arm would hit itself"


@dataclass(frozen=True)
class ArmShapes:
    """Sizes (metres, half extents) of the arm's solid parts; the simulator's collision geoms use them."""

    base_radius: float = 0.055  # the base plate, from the table up to base_plate_height
    base_plate_height: float = 0.024
    column_radius: float = 0.04  # the yaw column above the plate, up to the shoulder servo
    shoulder_servo_half: tuple[float, float, float] = (0.022, 0.03, 0.02)
    upper_half: tuple[float, float] = (0.012, 0.018)  # (across the arm's plane, in it) around the link
    fore_half: tuple[float, float] = (0.011, 0.015)
    elbow_servo: tuple[float, float] = (0.02, 0.026)  # radius, half length along the joint axis
    wrist_servo: tuple[float, float] = (0.018, 0.024)
    hand_half: tuple[float, float] = (0.016, 0.016)
    palm_half: tuple[float, float, float] = (0.012, 0.036, 0.012)  # tool frame
    finger_half_width: float = 0.011  # along the tool's z axis
    finger_span: float = 0.036  # half the open fingers' extent along the tool's y axis
    housing_half: tuple[float, float, float] = (0.012, 0.03, 0.01)  # tool frame
    housing_offset: tuple[float, float, float] = (-0.014, 0.0, 0.004)  # from the camera's origin, tool frame


SHAPES = ArmShapes()

# Points per metre of a part's axis where it is tested against a cylinder or another part (5 mm apart).
_SAMPLES_PER_M = 200.0


@dataclass(frozen=True)
class Part:
    """Boxes of one part over a batch of poses: centres (N, 3), axes as columns of R (N, 3, 3), and the half
    extents (3,) along them (the same for every pose)."""

    name: str
    centre: np.ndarray
    R: np.ndarray
    half: np.ndarray

    def lowest_z(self) -> np.ndarray:
        return self.centre[:, 2] - np.abs(self.R[:, 2, :]) @ self.half

    def capsule(self) -> tuple[np.ndarray, np.ndarray, float]:
        """The segments (N, 3) x 2 along the box's longest axis and the radius of the cross-section's corner."""
        k = int(np.argmax(self.half))
        others = [i for i in range(3) if i != k]
        a = self.R[:, :, k] * self.half[k]
        return self.centre - a, self.centre + a, float(math.hypot(*self.half[others]))

    def samples(self) -> tuple[np.ndarray, float]:
        """Points (N, n, 3) along the capsule's segment, at most 5 mm apart, and its radius."""
        p, q, r = self.capsule()
        n = max(2, int(math.ceil(2.0 * float(np.max(self.half)) * _SAMPLES_PER_M)) + 1)
        t = np.linspace(0.0, 1.0, n)[None, :, None]
        return p[:, None, :] + t * (q - p)[:, None, :], r


def _frames(yaw: np.ndarray, elevation: np.ndarray) -> np.ndarray:
    """Axes (N, 3, 3) of a link in the arm's plane: x along the link, y the joint axis, z completing them."""
    cy, sy, ce, se = np.cos(yaw), np.sin(yaw), np.cos(elevation), np.sin(elevation)
    R = np.empty(yaw.shape + (3, 3))
    R[:, :, 0] = np.stack([ce * cy, ce * sy, se], axis=-1)
    R[:, :, 1] = np.stack([-sy, cy, np.zeros_like(sy)], axis=-1)
    R[:, :, 2] = np.cross(R[:, :, 0], R[:, :, 1])
    return R


def arm_parts(angles_deg, profile: RobotProfile, shapes: ArmShapes = SHAPES) -> dict[str, Part]:
    """The arm's solid parts at joint angles (N, 5) in degrees (kinematic convention), by name."""
    a = np.asarray(angles_deg, dtype=float).reshape(-1, 5)
    t1, t2, t3, t4 = (np.radians(a[:, i]) for i in range(4))
    L = profile.links
    a2, a3 = -t2, -(t2 + t3)
    shoulder = np.array([0.0, 0.0, L.base_height])
    R_up, R_fore = _frames(t1, a2), _frames(t1, a3)
    elbow = shoulder + L.link1 * R_up[:, :, 0]
    wrist = elbow + L.link2 * R_fore[:, :, 0]
    mount = L.tool_length - L.tool
    T = fk_T_world_tool(a, profile)
    R_tool, tool = T[:, :3, :3], T[:, :3, 3]
    s = shapes

    def in_tool(name: str, centre_tool, half) -> Part:
        return Part(name, tool + R_tool @ np.asarray(centre_tool, dtype=float), R_tool, np.asarray(half, float))

    def servo(r_len: tuple[float, float]) -> np.ndarray:
        return np.array([r_len[0], r_len[1], r_len[0]])

    fingers_len = L.tool - 2 * s.palm_half[0]  # from the palm's front face to the finger tips
    cam = np.asarray(profile.T_tool_cam, dtype=float)[:3, 3]
    parts = [
        Part("upper arm", shoulder + 0.5 * L.link1 * R_up[:, :, 0], R_up, np.array([L.link1 / 2, *s.upper_half])),
        Part("elbow servo", elbow, R_up, servo(s.elbow_servo)),
        Part("forearm", elbow + 0.5 * L.link2 * R_fore[:, :, 0], R_fore, np.array([L.link2 / 2, *s.fore_half])),
        Part("wrist servo", wrist, R_fore, servo(s.wrist_servo)),
        Part("hand", wrist + 0.5 * mount * R_tool[:, :, 0], R_tool, np.array([mount / 2, *s.hand_half])),
        in_tool("palm", (-L.tool + s.palm_half[0], 0.0, 0.0), s.palm_half),
        in_tool("gripper", (-fingers_len / 2, 0.0, 0.0), (fingers_len / 2, s.finger_span, s.finger_half_width)),
        in_tool("camera housing", cam + np.asarray(s.housing_offset), s.housing_half),
    ]
    return {p.name: p for p in parts}


# Parts tested against the base and against each other; a joint joins every pair left out.
AGAINST_BASE_PLATE = ("upper arm", "elbow servo", "forearm", "wrist servo", "hand", "palm", "gripper",
                      "camera housing")
AGAINST_COLUMN = ("forearm", "wrist servo", "hand", "palm", "gripper", "camera housing")
SELF_PAIRS = (("gripper", "upper arm"), ("palm", "upper arm"), ("hand", "upper arm"),
              ("camera housing", "upper arm"), ("gripper", "forearm"), ("palm", "forearm"),
              ("camera housing", "forearm"), ("gripper", "elbow servo"), ("camera housing", "elbow servo"))

NONE, HITS_BASE, HITS_TABLE, HITS_ITSELF = 0, 1, 2, 3
REASONS = {HITS_BASE: REASON_HITS_BASE, HITS_TABLE: REASON_HITS_TABLE, HITS_ITSELF: REASON_HITS_ITSELF}


def _in_cylinder(points: np.ndarray, radius: float, z0: float, z1: float, r: float) -> np.ndarray:
    """(N,): whether any ball (points (N, n, 3), radius r) reaches into the vertical cylinder around z."""
    dr = np.maximum(np.hypot(points[..., 0], points[..., 1]) - radius, 0.0)
    dz = np.maximum(np.maximum(z0 - points[..., 2], points[..., 2] - z1), 0.0)
    return np.any(dr * dr + dz * dz < r * r, axis=-1)


def _segment_distance(points: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N, n): distances of points (N, n, 3) to the segments p-q (N, 3)."""
    d = q - p
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-18)
    t = np.clip(np.einsum("inj,ij->in", points - p[:, None, :], d) / dd[:, None], 0.0, 1.0)
    return np.linalg.norm(points - (p[:, None, :] + t[..., None] * d[:, None, :]), axis=-1)


def collision_codes(angles_deg, profile: RobotProfile, table_z: float = 0.0,
                    shapes: ArmShapes = SHAPES) -> np.ndarray:
    """For joint angles (..., 5): NONE, or the first collision of HITS_BASE, HITS_TABLE, HITS_ITSELF."""
    a = np.asarray(angles_deg, dtype=float)
    lead = a.shape[:-1]
    parts = arm_parts(a, profile, shapes)
    n = int(np.prod(lead, dtype=int))
    base = np.zeros(n, dtype=bool)
    top = profile.links.base_height - shapes.shoulder_servo_half[2]
    for name in AGAINST_BASE_PLATE:
        pts, r = parts[name].samples()
        base |= _in_cylinder(pts, shapes.base_radius, table_z, table_z + shapes.base_plate_height, r)
        if name in AGAINST_COLUMN:
            base |= _in_cylinder(pts, shapes.column_radius, table_z, top, r)
    table = np.min([p.lowest_z() for p in parts.values()], axis=0) < table_z
    itself = np.zeros(n, dtype=bool)
    for pa, pb in SELF_PAIRS:
        pts, ra = parts[pa].samples()
        p, q, rb = parts[pb].capsule()
        itself |= np.any(_segment_distance(pts, p, q) < ra + rb, axis=-1)
    codes = np.where(base, HITS_BASE, np.where(table, HITS_TABLE, np.where(itself, HITS_ITSELF, NONE)))
    return codes.reshape(lead)


def collision_reason(angles_deg, profile: RobotProfile, table_z: float = 0.0,
                     shapes: ArmShapes = SHAPES) -> str | None:
    """Why the arm at ``angles_deg`` (5,) would collide (base, table, itself), or None when it is clear."""
    code = int(collision_codes(np.asarray(angles_deg, dtype=float)[None, :], profile, table_z, shapes)[0])
    return REASONS.get(code)
