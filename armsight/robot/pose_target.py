"""The pose-target search: the vendor's ``set_pose_target`` semantics, without its two bugs.

Try the requested pitch, then pitches stepping outward from it by ``resolution`` degrees (pitch + d before
pitch - d), keeping only those inside ``pitch_range`` taken as ABSOLUTE bounds (the vendor reads them as
distances from the requested pitch). The first pitch that has a solution wins; of its solutions the one
closest to the current pulses (smallest sum of absolute pulse changes) is returned as integer pulses for
servos 1..5. The roll is its own argument (the vendor passes the resolution in its place). No solution
means unreachable, with the reason; the answer is never a clamped pose.

Nearly always the first reachable pitch wins, and :mod:`armsight.robot.pitch_search` finds it in closed form and
answers from one evaluation there; otherwise the search is one :func:`armsight.robot.ik.ik_batch` call over every
candidate pitch (the same answer either way). A solution whose arm would hit the table, the base or itself
(:mod:`armsight.robot.collision`) is skipped like an unreachable one; when every pitch is skipped so, the reason
says which collision stopped the requested pitch (or the nearest one to it that had a solution).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from armsight.errors import ConfigError
from armsight.robot.collision import NONE, REASONS, collision_codes
from armsight.robot.ik import N_BRANCHES, arm_constants, ik_batch
from armsight.robot.pitch_search import first_clear_pitch, search_grid, search_pitches  # noqa: F401 (re-exported)
from armsight.robot.profile import RobotProfile

REASON_OUT_OF_REACH = "out of reach"
REASON_BELOW_TABLE = "below the table"
REASON_JOINT_LIMIT = "joint limit"

TABLE_Z = 0.0


@dataclass(frozen=True)
class PoseTargetResult:
    """The answer of :func:`set_pose_target`.

    ``pulses`` are integers for servos 1..5 (None when unreachable); ``pitch_deg`` is the pitch found.
    ``angles_deg`` and ``pulses_exact`` are the chosen solution before rounding to integer pulses.
    ``variation`` is the sum of absolute pulse changes from the current pulses to ``pulses``.
    ``pitches_tried`` counts the pitches of the search up to and including the winning one (all of them
    when unreachable); ``solutions`` is how many solutions the winning pitch had.
    """

    reachable: bool
    pulses: tuple[int, ...] | None
    pitch_deg: float | None
    reason: str | None
    roll_deg: float = 0.0
    yaw_deg: float | None = None
    angles_deg: tuple[float, ...] | None = None
    pulses_exact: tuple[float, ...] | None = None
    variation: float | None = None
    pitches_tried: int = 0
    solutions: int = 0


def _check_position(position) -> tuple[float, float, float]:
    try:
        x, y, z = (float(v) for v in position)
    except (TypeError, ValueError):
        x = y = z = math.nan
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise ConfigError("position must be three finite numbers x, y, z in metres", key="position",
                          value=np.asarray(position).tolist())
    return x, y, z


def _check_pulses(pulses, profile: RobotProfile, key: str = "current_pulses") -> list[float]:
    n = len(profile.joints)
    try:
        c = [float(v) for v in pulses]
    except (TypeError, ValueError):
        c = []
    if len(c) != n or not all(math.isfinite(v) for v in c):
        raise ConfigError(f"expected {n} pulses for servos {list(profile.arm_servo_ids)}", key=key,
                          value=np.asarray(pulses).tolist())
    return c


def integer_pulse_bounds(profile: RobotProfile) -> tuple[np.ndarray, np.ndarray]:
    """The smallest and largest integer pulse of each arm servo whose angle is inside the joint limits
    (tolerance included) and inside the servo's 0..1000 range."""
    c = arm_constants(profile)
    return c.pulse_int_lo.copy(), c.pulse_int_hi.copy()


def round_pulses(pulses_exact: np.ndarray, profile: RobotProfile) -> np.ndarray:
    """Nearest integer pulses inside the servo range and the joint limits (see ArmConstants.round_pulses)."""
    return arm_constants(profile).round_pulses(pulses_exact)


def integer_pulses_nearest_fk(pulses_exact, target, profile: RobotProfile) -> tuple[int, ...]:
    """The integer pulses (servos 1..5) whose tool point lies closest to ``target``: the base and the roll
    rounded to nearest, and the floor/ceil choice of shoulder, elbow and wrist whose tool point is closest in
    the arm's plane.

    Plain rounding leaves up to ~1.6 mm at the tool (half a 0.24 degree pulse on every joint, adding up
    along the arm); choosing the roundings that cancel in the plane leaves about half of that. The base's
    half pulse moves the tool sideways, which the others cannot undo, so nearest is already its best. The
    choices stay inside the servo range and the joint limits. Plain floats: eight planar FKs cost less so
    than one numpy call per step.
    """
    c = arm_constants(profile)
    L = profile.links
    e = [float(v) for v in pulses_exact]
    x, y, z = (float(v) for v in target)
    lo, hi, centre, scale, offset = c.int_lo_t, c.int_hi_t, c.centre_t, c.scale_t, c.offset_t
    radians, cos, sin, floor = math.radians, math.cos, math.sin, math.floor

    p1, p5 = min(max(round(e[0]), lo[0]), hi[0]), min(max(round(e[4]), lo[4]), hi[4])
    t1 = radians((p1 - centre[0]) / scale[0] + offset[0])
    r_t = x * cos(t1) + y * sin(t1)  # the target in the plane the rounded base yaw turns to
    z_t = z - L.base_height
    L1, L2, Lt = L.link1, L.link2, L.tool_length
    half_pi = 0.5 * math.pi
    best = (p1, min(max(round(e[1]), lo[1]), hi[1]), min(max(round(e[2]), lo[2]), hi[2]),
            min(max(round(e[3]), lo[3]), hi[3]), p5)
    best_d = math.inf
    f2, f3, f4 = floor(e[1]), floor(e[2]), floor(e[3])
    c3 = {min(max(f3, lo[2]), hi[2]), min(max(f3 + 1, lo[2]), hi[2])}
    c4 = {min(max(f4, lo[3]), hi[3]), min(max(f4 + 1, lo[3]), hi[3])}
    t3s = [(p3, radians((p3 - centre[2]) / scale[2] + offset[2])) for p3 in c3]
    t4s = [(p4, radians((p4 - centre[3]) / scale[3] + offset[3])) for p4 in c4]
    for p2 in {min(max(f2, lo[1]), hi[1]), min(max(f2 + 1, lo[1]), hi[1])}:
        a2 = -radians((p2 - centre[1]) / scale[1] + offset[1])
        r2, z2 = L1 * cos(a2), L1 * sin(a2)
        for p3, t3 in t3s:
            a3 = a2 - t3
            r3, z3 = L2 * cos(a3), L2 * sin(a3)
            for p4, t4 in t4s:
                ee = a3 - t4 - half_pi
                dr = r2 + r3 + Lt * cos(ee) - r_t
                dz = z2 + z3 + Lt * sin(ee) - z_t
                d = dr * dr + dz * dz
                if d < best_d:
                    best, best_d = (p1, p2, p3, p4, p5), d
    return best


def set_pose_target(position, pitch: float, pitch_range: tuple[float, float] | list[float], resolution: float,
                    current_pulses, roll: float = 0.0, *, profile: RobotProfile,
                    table_z: float = TABLE_Z, fk_rounding: bool = True) -> PoseTargetResult:
    """Pulses for servos 1..5 that put the tool point at ``position`` (metres, world frame) at the first pitch
    of the search that has a solution, closest to ``current_pulses``; or unreachable with the reason
    ("below the table", "out of reach", "joint limit", or the collision:
    :data:`~armsight.robot.collision.REASON_HITS_TABLE`, ``REASON_HITS_BASE``, ``REASON_HITS_ITSELF``).

    The chosen solution is exact (``angles_deg``, ``pulses_exact``); the integer ``pulses`` are the floor/ceil
    choice whose tool point is closest to the target (:func:`integer_pulses_nearest_fk`), or the nearest
    integers with ``fk_rounding=False``.
    """
    p = _check_position(position)
    current = _check_pulses(current_pulses, profile)
    grid = search_grid(pitch, pitch_range, resolution)
    pitches = grid.pitches
    roll = float(roll)
    if not math.isfinite(roll):
        raise ConfigError("roll must be a finite number of degrees", key="roll", value=roll)
    if pitches.size == 0:
        raise ConfigError("no pitch of the search lies inside pitch_range (absolute bounds)", key="pitch_range",
                          value=[float(v) for v in pitch_range])
    if p[2] < table_z:
        return PoseTargetResult(False, None, None, REASON_BELOW_TABLE, roll_deg=roll)

    consts = arm_constants(profile)
    fast = first_clear_pitch(p, roll, grid, profile, table_z)
    if fast is not None:
        i, solutions = fast
    else:
        i, solutions, reason = _search_batch(p, pitches, roll, profile, table_z)
        if not solutions:
            return PoseTargetResult(False, None, None, reason, roll_deg=roll, pitches_tried=int(pitches.size))

    best, best_exact, best_cost = solutions[0], consts.pulses_of(solutions[0]), math.inf
    for sol in solutions:
        exact = consts.pulses_of(sol)
        cost = sum(abs(e - c) for e, c in zip(exact, current, strict=True))
        if cost < best_cost:
            best, best_exact, best_cost = sol, exact, cost
    ints = integer_pulses_nearest_fk(best_exact, p, profile) if fk_rounding else consts.round_pulses_of(best_exact)
    return PoseTargetResult(
        reachable=True,
        pulses=tuple(ints),
        pitch_deg=float(pitches[i]),
        reason=None,
        roll_deg=best[4],
        yaw_deg=best[0],
        angles_deg=best,
        pulses_exact=tuple(best_exact),
        variation=float(sum(abs(n - c) for n, c in zip(ints, current, strict=True))),
        pitches_tried=i + 1,
        solutions=len(solutions),
    )


def _search_batch(p: tuple[float, float, float], pitches: np.ndarray, roll: float, profile: RobotProfile,
                  table_z: float) -> tuple[int, list[tuple[float, ...]], str | None]:
    """The search over every pitch in one :func:`ik_batch` call, collisions by :func:`collision_codes`: the
    index of the winning pitch and its clear solutions, or no solutions and the reason."""
    batch = ik_batch(np.array(p), pitches, roll, profile=profile)
    has = batch.any_valid
    valid_at = np.flatnonzero(has)
    solutions: list[tuple[float, ...]] = []
    collided: int = NONE
    i = 0
    if valid_at.size:
        # The first pitch with a solution alone, as it nearly always wins; the rest in one batch if it does not.
        i = int(valid_at[0])
        first = batch.solutions_at(i)
        codes = collision_codes(np.array(first), profile, table_z)
        solutions = [sol for sol, c in zip(first, codes, strict=True) if c == NONE]
        collided = int(codes[0]) if not solutions else NONE
        if not solutions and valid_at.size > 1:
            rest = valid_at[1:]
            codes = collision_codes(batch.angles_deg[rest], profile, table_z)  # (m, 2)
            clear = batch.valid[rest] & (codes == NONE)
            ok = np.flatnonzero(clear.any(axis=1))
            if ok.size:
                i = int(rest[ok[0]])
                solutions = [tuple(float(v) for v in batch.angles_deg[i, br]) for br in range(N_BRANCHES)
                             if clear[ok[0], br]]
    if solutions:
        return i, solutions, None
    if collided != NONE:
        return i, [], REASONS[collided]
    return i, [], REASON_JOINT_LIMIT if batch.reachable.any() else REASON_OUT_OF_REACH


# --- the vendor's service, as plain data ------------------------------------------------------------------


@dataclass
class SetPoseTargetRequest:
    """The vendor's ``/kinematics/set_pose_target`` request. ``roll`` is ours (the vendor has none and
    passes the resolution in its place); it defaults to 0, the course's gripper roll."""

    position: list[float]
    pitch: float
    pitch_range: list[float] = field(default_factory=lambda: [-90.0, 90.0])
    resolution: float = 1.0
    duration: float = 1.0
    roll: float = 0.0


@dataclass
class SetPoseTargetResponse:
    """The vendor's response: ``pulse`` for servos 1..5 (empty when unsuccessful), ``current_pulse`` as given,
    ``rpy`` = [roll, pitch, yaw] in degrees of the solution, ``min_variation`` = sum of absolute pulse changes.
    ``reason`` is ours: empty on success, else why the target is unreachable."""

    success: bool
    pulse: list[int]
    current_pulse: list[int]
    rpy: list[float]
    min_variation: float
    reason: str = ""


def handle_set_pose_target(req: SetPoseTargetRequest, current_pulses, profile: RobotProfile
                           ) -> SetPoseTargetResponse:
    """The service handler, pure: the caller supplies the current pulses (read back from the bus) and sends
    the move itself (the pulses over ``req.duration``) when ``success``."""
    if not (math.isfinite(float(req.duration)) and float(req.duration) >= 0.0):
        raise ConfigError("duration must be a non-negative number of seconds", key="duration", value=req.duration)
    current = [int(round(float(v))) for v in _check_pulses(current_pulses, profile)]
    res = set_pose_target(req.position, req.pitch, req.pitch_range, req.resolution, current, roll=req.roll,
                          profile=profile)
    if not res.reachable:
        return SetPoseTargetResponse(False, [], current, [], 0.0, reason=res.reason or "")
    return SetPoseTargetResponse(True, list(res.pulses), current, [res.roll_deg, res.pitch_deg, res.yaw_deg],
                                 float(res.variation), reason="")
