"""Analytic inverse kinematics of the JetArm for a tool position, a pitch and a roll.

The arm is a yawing base carrying a planar three-link chain (shoulder, elbow, wrist pitch) and a wrist
roll. Solving, in the course's convention (``shared/jetarm.md``):

- base yaw ``t1 = atan2(y, x)``; when that is outside the base limit the arm folds over the top instead:
  ``t1 -+ 180`` with the horizontal distance ``r`` negated (the arm reaches backwards in the turned plane);
- in the arm's plane the tool direction is ``(cos e, sin e)`` with ``e = -pitch``, so the wrist point is the
  tool point minus ``Lt`` along it;
- the elbow ``t3`` from the law of cosines on the shoulder-to-wrist distance: two branches, ``+acos``
  (elbow up) and ``-acos`` (elbow down);
- the shoulder ``t2`` from the direction of the wrist point; the wrist pitch ``t4`` closes the requested
  pitch (``pitch = 90 + t2 + t3 + t4``); the wrist roll is ``t5 = roll``.

Every angle is then wrapped by whole turns into its joint's window and checked against the profile's
limits. Everything broadcasts: a position of shape (..., 3) against pitches of shape (...), so a whole
pitch search is one numpy evaluation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from armsight.robot.profile import LIMIT_TOLERANCE_DEG, RobotProfile

# Branch index along the second-to-last axis of IKBatch arrays.
ELBOW_UP = 0
ELBOW_DOWN = 1
N_BRANCHES = 2
_BRANCH_SIGN = np.array([1.0, -1.0])  # ELBOW_UP, ELBOW_DOWN

# Slack on |cos t3| <= 1 so that a target exactly at full stretch (the arm straight up) stays solvable.
_COS_SLACK = 1e-9


@dataclass(frozen=True)
class ArmConstants:
    """The numbers of a profile that the IK hot path needs, gathered once into floats and arrays.

    Derived from the profile only (one source of truth); :func:`arm_constants` builds them once per profile,
    so a search does not walk the profile's joints on every call.
    """

    lower_deg: np.ndarray  # (5,) joint limits widened by the vendor's tolerance
    upper_deg: np.ndarray
    offset_deg: np.ndarray  # (5,) pulse = (angle - offset) * pulses_per_deg + centre
    pulses_per_deg: np.ndarray
    centre: np.ndarray  # (5,) each joint's pulse_centre
    pulse_int_lo: np.ndarray  # (5,) smallest / largest integer pulse inside the limits and 0..1000
    pulse_int_hi: np.ndarray
    lower_rad: tuple[float, ...]  # the widened limits as plain floats in radians, for the search
    width_rad: tuple[float, ...]
    elbow_needs_wrap: bool  # False when the elbow's window lies inside [-180, 180]
    # plain-float copies for the per-solution work after a search (numpy on 5 numbers costs more)
    lower_t: tuple[float, ...] = ()
    offset_t: tuple[float, ...] = ()
    scale_t: tuple[float, ...] = ()
    centre_t: tuple[float, ...] = ()
    int_lo_t: tuple[int, ...] = ()
    int_hi_t: tuple[int, ...] = ()

    @staticmethod
    def of(profile: RobotProfile) -> ArmConstants:
        js = profile.joints
        lower = np.array([j.lower_deg for j in js]) - LIMIT_TOLERANCE_DEG
        upper = np.array([j.upper_deg for j in js]) + LIMIT_TOLERANCE_DEG
        offset = np.array([j.offset_deg for j in js])
        scale = np.array([1.0 / (j.sign * j.deg_per_pulse) for j in js])
        centre = np.array([float(j.pulse_centre) for j in js])
        a = (lower - offset) * scale + centre
        b = (upper - offset) * scale + centre
        lo = np.maximum([j.pulse_min for j in js], np.ceil(np.minimum(a, b) - 1e-9))
        hi = np.minimum([j.pulse_max for j in js], np.floor(np.maximum(a, b) + 1e-9))
        return ArmConstants(lower, upper, offset, scale, centre, lo, hi, tuple(float(v) for v in np.radians(lower)),
                            tuple(float(v) for v in np.radians(upper - lower)),
                            bool(lower[2] < -180.0 or upper[2] > 180.0),
                            tuple(lower.tolist()), tuple(offset.tolist()), tuple(scale.tolist()),
                            tuple(centre.tolist()), tuple(int(v) for v in lo), tuple(int(v) for v in hi))

    def pulses(self, angles_deg: np.ndarray) -> np.ndarray:
        """Unrounded pulses (..., 5) from joint angles (..., 5), as ``RobotProfile.pulses``."""
        return (np.asarray(angles_deg, dtype=float) - self.offset_deg) * self.pulses_per_deg + self.centre

    def round_pulses(self, pulses_exact: np.ndarray) -> np.ndarray:
        """Nearest integer pulses; a pulse whose nearest integer would leave the servo's range or the joint's
        limits takes the nearest integer inside them. Rounding, not clamping: the exact pulse is inside the
        limits already (IK checked it), so the result moves by less than one pulse (0.24 degrees)."""
        return np.minimum(np.maximum(np.rint(pulses_exact), self.pulse_int_lo), self.pulse_int_hi).astype(int)

    def pulses_of(self, angles_deg: tuple[float, ...] | list[float]) -> list[float]:
        """``pulses`` for one solution, in plain floats."""
        return [(a - o) * s + c for a, o, s, c in zip(angles_deg, self.offset_t, self.scale_t, self.centre_t,
                                                      strict=True)]

    def round_pulses_of(self, pulses_exact: list[float]) -> list[int]:
        """``round_pulses`` for one solution, in plain ints (round() is half-to-even, like np.rint)."""
        return [min(max(round(p), lo), hi) for p, lo, hi in zip(pulses_exact, self.int_lo_t, self.int_hi_t,
                                                                   strict=True)]


# Profiles are read once and never change, so their constants are gathered once per profile object.
_CONSTANTS: dict[int, tuple[RobotProfile, ArmConstants]] = {}


def arm_constants(profile: RobotProfile) -> ArmConstants:
    hit = _CONSTANTS.get(id(profile))
    if hit is None or hit[0] is not profile:
        hit = _CONSTANTS[id(profile)] = (profile, ArmConstants.of(profile))
    return hit[1]


def _wrap(angle_deg: np.ndarray | float, lower_deg: float) -> np.ndarray:
    """Shift an angle (degrees) by whole turns so it lands in [lower - tol, lower - tol + 360).

    Every JetArm joint window is narrower than a full turn, so at most one representative can be inside it;
    this picks that one when it exists (the limit check decides).
    """
    lo = lower_deg - LIMIT_TOLERANCE_DEG
    return angle_deg - 360.0 * np.floor((angle_deg - lo) * (1.0 / 360.0))


def _in_window(angle_rad: np.ndarray, lo_rad: float, width_rad: float) -> np.ndarray:
    """Whether some whole-turn shift of the angle lies in [lo, lo + width]. floor() rather than np.mod:
    the same result at a fraction of the cost, which matters inside the pitch search."""
    w = angle_rad - lo_rad
    w -= _TWO_PI * np.floor(w * (1.0 / _TWO_PI))
    return w <= width_rad


_TWO_PI = 2.0 * math.pi


def _index(index: tuple[int, ...] | int) -> tuple:
    return (slice(None), *(index if isinstance(index, tuple) else (index,)))


@dataclass(frozen=True)
class IKBatch:
    """Candidate solutions for positions x pitches, two elbow branches each (index ELBOW_UP, ELBOW_DOWN).

    Public views: ``angles_deg`` (..., 2, 5), joint angles in degrees (kinematic convention) wrapped into the
    joint windows; ``valid`` (..., 2), the branch exists and every joint is inside its limits; ``any_valid``
    (...); ``reachable`` (...), the wrist point is within the arm's reach whatever the limits (tells "out of
    reach" from "joint limit"); ``folded`` (the position's shape), the base folded over the top (t1 -+ 180,
    r negated) because the plain yaw was outside the base limit.

    Inside, the shoulder, elbow and wrist angles are kept raw, in radians and branch-first (2, ...), and
    wrapped and assembled only when asked: a pitch search needs them at one pitch only.
    """

    t1_deg: np.ndarray | float
    t2_rad: np.ndarray
    t3_rad: np.ndarray
    t4_rad: np.ndarray
    t5_deg: np.ndarray | float
    valid_branches: np.ndarray  # (2, ...)
    reachable: np.ndarray
    folded: np.ndarray | bool
    profile: RobotProfile

    @property
    def valid(self) -> np.ndarray:
        return np.moveaxis(self.valid_branches, 0, -1)

    @property
    def any_valid(self) -> np.ndarray:
        return self.valid_branches.any(axis=0)

    def _assemble(self, t2: np.ndarray, t3: np.ndarray, t4: np.ndarray, t1, t5) -> np.ndarray:
        """(..., 2, 5) degrees from branch-first raw radians (2, ...) and t1/t5 over (...)."""
        j = self.profile.joints
        a = np.empty(np.shape(t2)[1:] + (N_BRANCHES, 5))
        a[..., 0] = np.asarray(t1)[..., None]
        a[..., 1] = np.moveaxis(_wrap(np.degrees(t2), j[1].lower_deg), 0, -1)
        a[..., 2] = np.moveaxis(_wrap(np.degrees(t3), j[2].lower_deg), 0, -1)
        a[..., 3] = np.moveaxis(_wrap(np.degrees(t4), j[3].lower_deg), 0, -1)
        a[..., 4] = np.asarray(t5)[..., None]
        return a

    @cached_property
    def angles_deg(self) -> np.ndarray:
        lead = self.t2_rad.shape[1:]
        return self._assemble(self.t2_rad, self.t3_rad, self.t4_rad, np.broadcast_to(self.t1_deg, lead),
                              np.broadcast_to(self.t5_deg, lead))

    def angles_at(self, index: tuple[int, ...] | int = ()) -> np.ndarray:
        """Both branches (2, 5) at one point of the batch (``index`` into the leading axes)."""
        lead = self.t2_rad.shape[1:]
        t1 = self.t1_deg if np.ndim(self.t1_deg) == 0 else np.broadcast_to(self.t1_deg, lead)[index]
        t5 = self.t5_deg if np.ndim(self.t5_deg) == 0 else np.broadcast_to(self.t5_deg, lead)[index]
        ix = _index(index)
        raw = np.array([self.t2_rad[ix], self.t3_rad[ix], self.t4_rad[ix]])
        if raw.ndim != 2:  # a partial index: the general path
            return self._assemble(raw[0], raw[1], raw[2], t1, t5)
        lower = arm_constants(self.profile).lower_deg[1:4, None]
        deg = np.degrees(raw)
        out = np.empty((N_BRANCHES, 5))
        out[:, 0] = t1
        out[:, 1:4] = (deg - 360.0 * np.floor((deg - lower) * (1.0 / 360.0))).T
        out[:, 4] = t5
        return out

    def solutions_at(self, i: int) -> list[tuple[float, ...]]:
        """The valid solutions at flat pitch index ``i`` of a single-position, 1-D pitch batch (the search's
        case), as tuples of plain floats in degrees: cheaper than numpy for two rows of five."""
        c = arm_constants(self.profile)
        lo2, lo3, lo4 = c.lower_t[1], c.lower_t[2], c.lower_t[3]
        t1, t5 = float(self.t1_deg), float(self.t5_deg)
        out = []
        for b in range(N_BRANCHES):
            if not self.valid_branches[b, i]:
                continue
            t2 = math.degrees(float(self.t2_rad[b, i]))
            t3 = math.degrees(float(self.t3_rad[b, i]))
            t4 = math.degrees(float(self.t4_rad[b, i]))
            out.append((t1, t2 - 360.0 * math.floor((t2 - lo2) / 360.0), t3 - 360.0 * math.floor((t3 - lo3) / 360.0),
                        t4 - 360.0 * math.floor((t4 - lo4) / 360.0), t5))
        return out

    def solutions(self, index: tuple[int, ...] | int = ()) -> np.ndarray:
        """The valid solutions (m, 5) at one point of the batch (``index`` into the leading axes)."""
        return self.angles_at(index)[self.valid_branches[_index(index)]]


def _base_scalar(x: float, y: float, roll: float,
                 profile: RobotProfile) -> tuple[float, float, float, bool, bool]:
    """Base yaw, signed horizontal reach, wrist roll, fold flag and the base/roll limit check for one
    position, in plain floats: numpy calls on scalars would cost more than the whole pitch batch."""
    j1, j5 = profile.joints[0], profile.joints[4]
    t1 = math.degrees(math.atan2(y, x))
    r = math.hypot(x, y)
    tol = LIMIT_TOLERANCE_DEG
    folded = not (j1.lower_deg - tol <= t1 <= j1.upper_deg + tol)
    if folded:
        t1, r = t1 - math.copysign(180.0, t1), -r
    t1 -= 360.0 * math.floor((t1 - (j1.lower_deg - tol)) / 360.0)
    t5 = roll - 360.0 * math.floor((roll - (j5.lower_deg - tol)) / 360.0)
    ok = (j1.lower_deg - tol <= t1 <= j1.upper_deg + tol) and (j5.lower_deg - tol <= t5 <= j5.upper_deg + tol)
    return t1, r, t5, folded, ok


def ik_batch(position: np.ndarray | list[float], pitch_deg: np.ndarray | float, roll_deg: np.ndarray | float = 0.0,
             *, profile: RobotProfile) -> IKBatch:
    """All IK candidates for tool positions (..., 3) at pitches (...) and rolls (...), broadcast together."""
    p = np.asarray(position, dtype=float)
    pitch = np.asarray(pitch_deg, dtype=float)
    L = profile.links
    L1, L2, Lt = L.link1, L.link2, L.tool_length
    c = arm_constants(profile)
    j1, j5 = profile.joints[0], profile.joints[4]

    if p.ndim == 1 and np.ndim(roll_deg) == 0:
        t1, r, t5, folded, base_ok = _base_scalar(float(p[0]), float(p[1]), float(roll_deg), profile)
        z = float(p[2])
    else:
        x, y, z = p[..., 0], p[..., 1], p[..., 2]
        t1 = np.degrees(np.arctan2(y, x))
        r = np.hypot(x, y)
        folded = ~j1.within_limits(t1)
        t1 = _wrap(np.where(folded, t1 - np.copysign(180.0, t1), t1), j1.lower_deg)
        r = np.where(folded, -r, r)
        t5 = _wrap(np.asarray(roll_deg, dtype=float), j5.lower_deg)
        base_ok = j1.within_limits(t1) & j5.within_limits(t5)

    pr = np.radians(pitch)
    rw = r - Lt * np.cos(pr)
    zw = (z - L.base_height) + Lt * np.sin(pr)
    c3 = (rw * rw + zw * zw - (L1 * L1 + L2 * L2)) * (0.5 / (L1 * L2))
    reachable = np.abs(c3) <= 1.0 + _COS_SLACK
    c3 = np.maximum(np.minimum(c3, 1.0), -1.0)
    q = np.arccos(c3)
    # The branches are t3 = +-q; the shoulder's correction atan2(L2 sin q, L1 + L2 cos q) just changes sign.
    # With equal links (the JetArm) the shoulder-elbow-wrist triangle is isosceles and the correction is q / 2.
    beta = 0.5 * q if L1 == L2 else np.arctan2(L2 * np.sqrt(1.0 - c3 * c3), L1 + L2 * c3)
    phi = np.arctan2(zw, rw)
    sign = _BRANCH_SIGN.reshape((N_BRANCHES,) + (1,) * q.ndim)
    t3 = sign * q
    a2 = phi + sign * beta  # elevation of the upper arm; t2 = -a2
    t4 = (pr - 0.5 * math.pi) + a2 - t3  # from pitch = 90 + t2 + t3 + t4

    valid = _in_window(-a2, c.lower_rad[1], c.width_rad[1])
    if c.elbow_needs_wrap:
        valid &= _in_window(t3, c.lower_rad[2], c.width_rad[2])
    else:  # t3 = +-acos(...) already lies in [-pi, pi], like the elbow's window
        valid &= (t3 >= c.lower_rad[2]) & (t3 <= c.lower_rad[2] + c.width_rad[2])
    valid &= _in_window(t4, c.lower_rad[3], c.width_rad[3])
    valid &= reachable & base_ok
    return IKBatch(t1_deg=t1, t2_rad=-a2, t3_rad=t3, t4_rad=t4, t5_deg=t5, valid_branches=valid,
                   reachable=reachable, folded=folded, profile=profile)


def solve_ik(position: np.ndarray | list[float], pitch_deg: float, roll_deg: float = 0.0,
             *, profile: RobotProfile) -> np.ndarray:
    """Every valid solution (m, 5), joint angles in degrees, for one position at one pitch (m = 0, 1 or 2)."""
    return ik_batch(np.asarray(position, dtype=float), float(pitch_deg), float(roll_deg), profile=profile).solutions()
