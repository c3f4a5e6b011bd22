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
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from armsight.errors import ConfigError
from armsight.robot import pitch_search as _ps
from armsight.robot.collision import NONE, REASONS, collision_codes
from armsight.robot.ik import N_BRANCHES, arm_constants, ik_batch
from armsight.robot.pitch_search import (  # noqa: F401 (re-exported)
    closed_form_search,
    closed_form_solver,
    first_clear_pitch,
    search_grid,
    search_pitches,
)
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
        x, y, z = position
        x, y, z = float(x), float(y), float(z)
    except (TypeError, ValueError):
        x = y = z = math.nan
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise ConfigError("position must be three finite numbers x, y, z in metres", key="position",
                          value=np.asarray(position).tolist())
    return x, y, z


def _check_pulses(pulses, profile: RobotProfile, key: str = "current_pulses") -> list[float]:
    n = len(profile.joints)
    try:
        c = list(map(float, pulses))
    except (TypeError, ValueError):
        c = []
    if len(c) != n or not all(map(math.isfinite, c)):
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
    e = [float(v) for v in pulses_exact]
    x, y, z = (float(v) for v in target)
    return _rounding(profile)(e[0], e[1], e[2], e[3], e[4], x, y, z)


_ROUNDINGS: dict[int, tuple[RobotProfile, Callable]] = {}


def _rounding(profile: RobotProfile) -> Callable:
    hit = _ROUNDINGS.get(id(profile))
    if hit is None or hit[0] is not profile:
        hit = _ROUNDINGS[id(profile)] = (profile, _nearest_fk_rounding(profile))
    return hit[1]


def _nearest_fk_rounding(profile: RobotProfile) -> Callable:
    """integer_pulses_nearest_fk for one arm. Every integer pulse's joint angle (and the shoulder's reach and
    height) is worked out once, with the same operations as per call, so the answers are the same numbers."""
    c = arm_constants(profile)
    L = profile.links
    lo, hi, centre, scale, offset = c.int_lo_t, c.int_hi_t, c.centre_t, c.scale_t, c.offset_t
    radians, cos, sin, floor = math.radians, math.cos, math.sin, math.floor
    L1, L2, Lt, h = L.link1, L.link2, L.tool_length, L.base_height
    half_pi = 0.5 * math.pi
    lo0, lo1, lo2, lo3, lo4 = lo
    hi0, hi1, hi2, hi3, hi4 = hi

    def angles(j: int, sign: float = 1.0) -> list[float]:  # index: the pulse (lo[j] .. hi[j])
        return [0.0] * lo[j] + [sign * radians((p - centre[j]) / scale[j] + offset[j]) for p in range(lo[j], hi[j] + 1)]

    t1_of = angles(0)
    cos1 = [cos(t) for t in t1_of]
    sin1 = [sin(t) for t in t1_of]
    a2_of = angles(1, -1.0)
    r2_of = [L1 * cos(a) for a in a2_of]
    z2_of = [L1 * sin(a) for a in a2_of]
    t3_of, t4_of = angles(2), angles(3)

    def looped(p1: int, p5: int, r_t: float, z_t: float, e1: float, e2: float, e3: float) -> tuple[int, ...]:
        """The eight choices in a loop, the first of the closest kept: the reference for ``rounding`` below."""
        best, best_d = None, math.inf
        f2, f3, f4 = floor(e1), floor(e2), floor(e3)
        for p2 in {min(max(f2, lo1), hi1), min(max(f2 + 1, lo1), hi1)}:
            a2, r2, z2 = a2_of[p2], r2_of[p2], z2_of[p2]
            for p3 in {min(max(f3, lo2), hi2), min(max(f3 + 1, lo2), hi2)}:
                a3 = a2 - t3_of[p3]
                r3, z3 = L2 * cos(a3), L2 * sin(a3)
                for p4 in {min(max(f4, lo3), hi3), min(max(f4 + 1, lo3), hi3)}:
                    ee = a3 - t4_of[p4] - half_pi
                    dr = r2 + r3 + Lt * cos(ee) - r_t
                    dz = z2 + z3 + Lt * sin(ee) - z_t
                    d = dr * dr + dz * dz
                    if d < best_d:
                        best, best_d = (p1, p2, p3, p4, p5), d
        if best is None:  # no finite distance: plain rounding
            return (p1, min(max(round(e1), lo1), hi1), min(max(round(e2), lo2), hi2), min(max(round(e3), lo3), hi3),
                    p5)
        return best

    # ``looped`` written out for the usual case (no joint at its limit, the closest choice alone): the same
    # distances; the loop's order of the choices matters only between equal distances, left to it
    block = """
    a3 = a2 - t3_{c}
    r23, z23 = r2 + L2 * cos(a3), z2 + L2 * sin(a3)
    ee = a3 - t4_a - half_pi
    dr = r23 + Lt * cos(ee) - r_t
    dz = z23 + Lt * sin(ee) - z_t
    d{n0} = dr * dr + dz * dz
    ee = a3 - t4_b - half_pi
    dr = r23 + Lt * cos(ee) - r_t
    dz = z23 + Lt * sin(ee) - z_t
    d{n1} = dr * dr + dz * dz"""
    src = """
def rounding(e0, e1, e2, e3, e4, x, y, z):
    p1, p5 = round(e0), round(e4)
    p1 = lo0 if p1 < lo0 else (hi0 if p1 > hi0 else p1)
    p5 = lo4 if p5 < lo4 else (hi4 if p5 > hi4 else p5)
    r_t = x * cos1[p1] + y * sin1[p1]  # the target in the plane the rounded base yaw turns to
    z_t = z - h
    i2, i3, i4 = floor(e1), floor(e2), floor(e3)
    if not (lo1 <= i2 < hi1 and lo2 <= i3 < hi2 and lo3 <= i4 < hi3):  # a joint at its limit
        return looped(p1, p5, r_t, z_t, e1, e2, e3)
    t3_a, t3_b, t4_a, t4_b = t3_of[i3], t3_of[i3 + 1], t4_of[i4], t4_of[i4 + 1]
    a2, r2, z2 = a2_of[i2], r2_of[i2], z2_of[i2]""" + block.format(c="a", n0=0, n1=1) + block.format(c="b", n0=2, n1=3)
    src += """
    a2, r2, z2 = a2_of[i2 + 1], r2_of[i2 + 1], z2_of[i2 + 1]""" + block.format(c="a", n0=4, n1=5)
    # the first smallest distance (min() of the eight and its index, as comparisons), and whether another equals it
    src += block.format(c="b", n0=6, n1=7) + """
    d, k, tie = d0, 0, False""" + "".join(f"""
    if d{n} < d:
        d, k, tie = d{n}, {n}, False
    elif d{n} == d:
        tie = True""" for n in range(1, 8)) + """
    if tie or not d < inf:  # a tie, or not a number: the loop's way with them
        return looped(p1, p5, r_t, z_t, e1, e2, e3)
    return p1, i2 + (k >> 2), i3 + ((k >> 1) & 1), i4 + (k & 1), p5
"""
    # ``rounding`` again, computing only the distances that can be the smallest. Candidate 0 (every joint floored)
    # is computed exactly; its tool point and the tool point's change for one pulse of the shoulder, the elbow and
    # the wrist (the derivatives there) give each other candidate's error vector to first order. A link of length
    # L turned by t moves its end by L t^2 / 2 at most beyond its first-order move, so each estimate is within
    # ``bound`` of the exact error: a candidate whose estimate exceeds the smallest estimate by more than twice
    # that is farther than some other one and cannot be the closest, nor tie with it. The others are computed
    # exactly (the same operations as above) and compared in the same order, so the answer is rounding's.
    k2, k3, k4 = -radians(1.0 / scale[1]), radians(1.0 / scale[2]), radians(1.0 / scale[3])  # radians a pulse

    def remainder(b2: int, b3: int, b4: int) -> float:
        s2 = b2 * k2  # the turns of the upper arm, the forearm and the tool from candidate 0's
        s3 = s2 - b3 * k3
        s4 = s3 - b4 * k4
        return 0.5 * (L1 * s2 * s2 + L2 * s3 * s3 + Lt * s4 * s4)

    bound = max(remainder(k >> 2, (k >> 1) & 1, k & 1) for k in range(8))
    twice_bound = repr(2.0 * bound * (1.0 + 1e-6) + 1e-10)  # and a margin for the floats' own rounding
    exact = """
    if v{n} <= lim:{pair}
        ee = a3{s} - t4_{w} - half_pi
        dr = r23 + Lt * cos(ee) - r_t
        dz = z23 + Lt * sin(ee) - z_t
        d = dr * dr + dz * dz
        if d < best:
            best, k, tie = d, {n}, False
        elif d == best:
            tie = True"""
    def pair(b2: int, b3: int) -> str:  # a3, r23 and z23 of the shoulder's and the elbow's choice
        if b2 == b3 == 0:  # candidate 0's (r2 + lc is r2 + L2 * cos(a3) there)
            return """
        r23, z23 = r2 + lc, z2 + ls"""
        load = """
        a2, r2, z2 = a2_of[i2 + 1], r2_of[i2 + 1], z2_of[i2 + 1]""" if b2 else ""
        return load + f"""
        a3 = a2 - t3_{"ab"[b3]}
        r23, z23 = r2 + L2 * cos(a3), z2 + L2 * sin(a3)"""

    step = {1: ("j4r", "j4z", "0"), 2: ("j3r", "j3z", "0"), 3: ("j4r", "j4z", "2"), 4: ("j2r", "j2z", "0"),
            5: ("j4r", "j4z", "4"), 6: ("j3r", "j3z", "4"), 7: ("j4r", "j4z", "6")}  # candidate n from candidate m
    screened = src.split("    a2, r2, z2 = a2_of[i2], r2_of[i2], z2_of[i2]")[0] + """
    a2, r2, z2 = a2_of[i2], r2_of[i2], z2_of[i2]
    a3_a = a2 - t3_a
    lc, ls = L2 * cos(a3_a), L2 * sin(a3_a)
    ee = a3_a - t4_a - half_pi
    tc, ts = Lt * cos(ee), Lt * sin(ee)
    pr, pz = r2 + lc + tc, z2 + ls + ts
    dr0, dz0 = pr - r_t, pz - z_t
    best = dr0 * dr0 + dz0 * dz0
    if not best < inf:
        return written_out(e0, e1, e2, e3, e4, x, y, z)
    j2r, j2z = -k2 * pz, k2 * pr
    j3r, j3z = k3 * (ls + ts), -k3 * (lc + tc)
    j4r, j4z = k4 * ts, -k4 * tc""" + "".join(f"""
    dr{n}, dz{n} = dr{m} + {jr}, dz{m} + {jz}
    v{n} = dr{n} * dr{n} + dz{n} * dz{n}""" for n, (jr, jz, m) in step.items()) + f"""
    lim = sqrt(min(best, v1, v2, v3, v4, v5, v6, v7)) + {twice_bound}
    lim *= lim
    k, tie = 0, False""" + "".join(exact.format(n=n, pair=pair(n >> 2, (n >> 1) & 1), s="" if n > 1 else "_a",
                                                w="ab"[n & 1]) for n in range(1, 8)) + """
    if tie:
        return looped(p1, p5, r_t, z_t, e1, e2, e3)
    return p1, i2 + (k >> 2), i3 + ((k >> 1) & 1), i4 + (k & 1), p5
"""
    # candidate 0's distance is computed as the written-out one's (r2 + lc + tc is r2 + L2 * cos(a3) + Lt * cos(ee))
    scope = dict(lo0=lo0, lo1=lo1, lo2=lo2, lo3=lo3, lo4=lo4, hi0=hi0, hi1=hi1, hi2=hi2, hi3=hi3, hi4=hi4,
                 cos1=cos1, sin1=sin1, a2_of=a2_of, r2_of=r2_of, z2_of=z2_of, t3_of=t3_of, t4_of=t4_of, h=h, L2=L2,
                 Lt=Lt, half_pi=half_pi, cos=cos, sin=sin, floor=floor, sqrt=math.sqrt, inf=math.inf, looped=looped,
                 k2=k2, k3=k3, k4=k4)
    exec(src, scope)  # noqa: S102 (our own text)
    written_out = scope["written_out"] = scope["rounding"]
    exec(screened, scope)  # noqa: S102
    rounding = scope["rounding"]
    rounding.looped = looped
    rounding.written_out = written_out
    rounding.source = screened
    written_out.source = src
    return rounding


def set_pose_target(position, pitch: float, pitch_range: tuple[float, float] | list[float], resolution: float,
                    current_pulses, roll: float = 0.0, *, profile: RobotProfile,
                    table_z: float = TABLE_Z, fk_rounding: bool = True, closed_form: bool = True
                    ) -> PoseTargetResult:
    """Pulses for servos 1..5 that put the tool point at ``position`` (metres, world frame) at the first pitch
    of the search that has a solution, closest to ``current_pulses``; or unreachable with the reason
    ("below the table", "out of reach", "joint limit", or the collision:
    :data:`~armsight.robot.collision.REASON_HITS_TABLE`, ``REASON_HITS_BASE``, ``REASON_HITS_ITSELF``).

    The chosen solution is exact (``angles_deg``, ``pulses_exact``); the integer ``pulses`` are the floor/ceil
    choice whose tool point is closest to the target (:func:`integer_pulses_nearest_fk`), or the nearest
    integers with ``fk_rounding=False``. ``closed_form=False`` runs the batch search alone (the same answers: the
    closed form is only faster).
    """
    hit = _ARMS.get(id(profile))
    if hit is None or hit[0] is not profile:
        hit = _ARMS[id(profile)] = _arm(profile)
    # the checks of _check_position and _check_pulses, written out: a sum of finite numbers is finite (times 0 it
    # is 0) unless it overflows (those then pass the checks themselves, which raise the errors)
    try:
        x, y, z = position
        x, y, z = float(x), float(y), float(z)
    except (TypeError, ValueError):
        x = y = z = _NAN
    if (x + y + z) * 0.0 != 0.0:
        x, y, z = _check_position(position)
    try:
        c0, c1, c2, c3, c4 = current_pulses
        c0, c1, c2, c3, c4 = float(c0), float(c1), float(c2), float(c3), float(c4)
    except (TypeError, ValueError):
        c0 = c1 = c2 = c3 = c4 = _NAN
    if (c0 + c1 + c2 + c3 + c4) * 0.0 != 0.0:
        c0, c1, c2, c3, c4 = _check_pulses(current_pulses, profile)  # five: _arm checked the arm
    last = _ps._LAST  # search_grid's answer to the same arguments as last time, without the call
    if pitch is last[0] and pitch_range is last[1] and resolution is last[2]:
        grid = last[3]
    else:
        grid = search_grid(pitch, pitch_range, resolution)
    roll = float(roll)
    if roll * 0.0 != 0.0:
        raise ConfigError("roll must be a finite number of degrees", key="roll", value=roll)
    if not grid.values:
        raise ConfigError("no pitch of the search lies inside pitch_range (absolute bounds)", key="pitch_range",
                          value=[float(v) for v in pitch_range])
    if z < table_z:
        return PoseTargetResult(False, None, None, REASON_BELOW_TABLE, roll_deg=roll)
    if closed_form and fk_rounding:
        res = hit[1](x, y, z, roll, grid, table_z, c0, c1, c2, c3, c4)
        if res is not None:
            return res
        closed_form = False  # it had no answer: the batch search's
    return _answer(x, y, z, roll, grid, table_z, (c0, c1, c2, c3, c4), profile, fk_rounding, closed_form)


def _fast_answer(profile: RobotProfile) -> Callable:
    """set_pose_target's common case for one arm, as ``answer(x, y, z, roll, grid, table_z, c0, .., c4)``: the
    closed form found the first reachable pitch (else None: :func:`_answer` takes over), the solution closest to
    the current pulses, the FK rounding and the result, with :func:`_answer`'s operations in the same order (the
    same numbers) written out for one or two solutions at one pitch."""
    c = arm_constants(profile)
    o0, o1, o2, o3, o4 = c.offset_t
    s0, s1, s2, s3, s4 = c.scale_t
    m0, m1, m2, m3, m4 = c.centre_t
    solve, rounding = closed_form_solver(profile), _rounding(profile)
    # the result is built without the frozen dataclass's __init__, whose eleven object.__setattr__ calls cost a
    # tenth of a search: the same object, its fields put in its __dict__ by the class's own __dict__ descriptor
    new, result, inf = object.__new__, PoseTargetResult, math.inf
    set_fields = PoseTargetResult.__dict__["__dict__"].__set__

    def answer(x, y, z, roll, grid, table_z, c0, c1, c2, c3, c4):
        found = solve(x, y, z, roll, grid, table_z)
        if found is None:
            return None
        i, t1, t5, g2, g3, g4, h2, h3, h4 = found
        e0, e4 = (t1 - o0) * s0 + m0, (t5 - o4) * s4 + m4
        e1, e2, e3 = (g2 - o1) * s1 + m1, (g3 - o2) * s2 + m2, (g4 - o3) * s3 + m3
        if h2 is None:
            best, n = (t1, g2, g3, g4, t5), 1
        else:  # the first stands unless the second costs less (a cost that is not a number loses)
            k0, k4 = abs(e0 - c0), abs(e4 - c4)
            cost = k0 + abs(e1 - c1) + abs(e2 - c2) + abs(e3 - c3) + k4
            f1, f2, f3 = (h2 - o1) * s1 + m1, (h3 - o2) * s2 + m2, (h4 - o3) * s3 + m3
            if k0 + abs(f1 - c1) + abs(f2 - c2) + abs(f3 - c3) + k4 < (cost if cost < inf else inf):
                best, e1, e2, e3 = (t1, h2, h3, h4, t5), f1, f2, f3
            else:
                best = (t1, g2, g3, g4, t5)
            n = 2
        ints = rounding(e0, e1, e2, e3, e4, x, y, z)
        n0, n1, n2, n3, n4 = ints
        res = new(result)
        set_fields(res, {"reachable": True, "pulses": ints, "pitch_deg": grid.values[i], "reason": None,
                         "roll_deg": t5, "yaw_deg": t1, "angles_deg": best, "pulses_exact": (e0, e1, e2, e3, e4),
                         # a float: the current pulses are floats
                         "variation": abs(n0 - c0) + abs(n1 - c1) + abs(n2 - c2) + abs(n3 - c3) + abs(n4 - c4),
                         "pitches_tried": i + 1, "solutions": n})
        return res

    return answer


def _answer(x: float, y: float, z: float, roll: float, grid, table_z: float, current: tuple[float, ...],
            profile: RobotProfile, fk_rounding: bool, closed_form: bool) -> PoseTargetResult:
    """set_pose_target once its arguments are checked, every case: the closed form (when asked for) or the batch
    search, the solution closest to the current pulses, the rounding and the result."""
    p = (x, y, z)
    fast = closed_form_search(profile)(p, roll, grid, table_z) if closed_form else None
    if fast is not None:
        i, solutions = fast
    else:
        i, solutions, reason = _search_batch(p, grid.pitches, roll, profile, table_z)
        if not solutions:
            return PoseTargetResult(False, None, None, reason, roll_deg=roll, pitches_tried=len(grid.values))
    c = arm_constants(profile)
    o0, o1, o2, o3, o4 = c.offset_t
    s0, s1, s2, s3, s4 = c.scale_t
    m0, m1, m2, m3, m4 = c.centre_t
    c0, c1, c2, c3, c4 = current
    # of the solutions the one closest to the current pulses: ArmConstants.pulses_of and the sum of absolute
    # changes, written out for five joints (the same operations in the same order; the base and the roll, the
    # same for every solution at one pitch, are worked out once)
    best = solutions[0]
    a0, a1, a2, a3, a4 = best
    e0, e4 = (a0 - o0) * s0 + m0, (a4 - o4) * s4 + m4
    k0, k4 = abs(e0 - c0), abs(e4 - c4)
    e1, e2, e3 = (a1 - o1) * s1 + m1, (a2 - o2) * s2 + m2, (a3 - o3) * s3 + m3
    if len(solutions) > 1:  # the first stands unless a smaller cost beats it
        best_cost = k0 + abs(e1 - c1) + abs(e2 - c2) + abs(e3 - c3) + k4
        if not best_cost < _INF:
            best_cost = _INF
        t1, t5, f0, f4, j0, j4 = a0, a4, e0, e4, k0, k4
        b0, b1, b2, b3, b4 = e0, e1, e2, e3, e4
        for sol in solutions[1:]:
            a0, a1, a2, a3, a4 = sol
            if a0 == t1 and a4 == t5:
                e0, e4, k0, k4 = f0, f4, j0, j4
            else:  # not at one pitch (cannot happen): the base and the roll of this one
                e0, e4 = (a0 - o0) * s0 + m0, (a4 - o4) * s4 + m4
                k0, k4 = abs(e0 - c0), abs(e4 - c4)
            e1, e2, e3 = (a1 - o1) * s1 + m1, (a2 - o2) * s2 + m2, (a3 - o3) * s3 + m3
            cost = k0 + abs(e1 - c1) + abs(e2 - c2) + abs(e3 - c3) + k4
            if cost < best_cost:
                best, best_cost = sol, cost
                b0, b1, b2, b3, b4 = e0, e1, e2, e3, e4
        e0, e1, e2, e3, e4 = b0, b1, b2, b3, b4
    if fk_rounding:
        ints = _rounding(profile)(e0, e1, e2, e3, e4, x, y, z)
    else:
        ints = tuple(c.round_pulses_of([e0, e1, e2, e3, e4]))
    n0, n1, n2, n3, n4 = ints
    variation = float(abs(n0 - c0) + abs(n1 - c1) + abs(n2 - c2) + abs(n3 - c3) + abs(n4 - c4))
    return PoseTargetResult(True, ints, grid.values[i], None, roll_deg=best[4], yaw_deg=best[0], angles_deg=best,
                            pulses_exact=(e0, e1, e2, e3, e4), variation=variation, pitches_tried=i + 1,
                            solutions=len(solutions))


_INF, _NAN = math.inf, math.nan


_ARMS: dict[int, tuple] = {}


def _arm(profile: RobotProfile) -> tuple:
    """What set_pose_target needs of one arm, built once: its common case (:func:`_fast_answer`)."""
    if len(profile.joints) != 5:
        raise ConfigError("set_pose_target is for arms of five joints", key="joints", value=len(profile.joints))
    return profile, _fast_answer(profile)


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
