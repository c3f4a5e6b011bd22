"""The pitch search's fast path: the first pitch whose wrist point is in reach, in closed form, then one exact
evaluation there.

The search (:func:`armsight.robot.pose_target.set_pose_target`) tries pitches in the order of
:func:`search_pitches` and takes the first with a solution clear of collisions. The wrist point is the tool
point minus the tool's length along the approach, so its distance from the shoulder is
``|W|^2 = R^2 + Lt^2 - 2 Lt R cos(pitch + delta)`` (``R``, ``delta``: the target's distance and direction from
the shoulder in the arm's plane), and the elbow's law of cosines is solvable exactly where ``cos(pitch + delta)``
lies in an interval: every reachable pitch lies on one or two arcs known in closed form. The grid pitch of
those arcs that comes first in search order is found directly (no pitch before it can be reached) and the IK
is evaluated there alone, in plain floats with the same operations as :func:`armsight.robot.ik.ik_batch` (numpy's
arccos and arctan2 on scalars, whose results are those of the array loops), so its answer is the batch's.

The arcs are widened by a margin, so they never miss a reachable pitch; when the pitch they give has no
solution after all (a joint limit, or the margin), or a solution is not provably clear of collisions
(:func:`armsight.robot.collision.plane_check`), :func:`first_clear_pitch` returns None and the caller runs the
full batch search, which gives the answer it always gave.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from armsight.errors import ConfigError
from armsight.robot.collision import plane_check
from armsight.robot.ik import _TWO_PI, arm_constants
from armsight.robot.profile import LIMIT_TOLERANCE_DEG, RobotProfile

# A search longer than this is a mistake in the arguments (a resolution of 1e-9 degrees, say).
MAX_SEARCH_PITCHES = 1_000_000
_COS_SLACK = 1e-9  # ik_batch's slack on |cos t3| <= 1
_ARC_COS_MARGIN = 1e-9  # the arcs' widening, in cosine (covers the rounding of |W|^2 many times over)
_ARC_DEG_MARGIN = 1e-6  # and in degrees
_INV_TWO_PI = 1.0 / _TWO_PI

def search_pitches(pitch: float, pitch_range: tuple[float, float] | list[float], resolution: float) -> np.ndarray:
    """The candidate pitches in search order: pitch, pitch + d, pitch - d, pitch + 2d, ... inside the
    absolute bounds ``pitch_range`` (both ends included)."""
    lo, hi = _check_range(pitch_range)
    pitch = float(pitch)
    res = float(resolution)
    if not math.isfinite(pitch):
        raise ConfigError("pitch must be a finite number of degrees", key="pitch", value=pitch)
    if not (math.isfinite(res) and res > 0.0):
        raise ConfigError("resolution must be a positive number of degrees", key="resolution", value=resolution)
    reach = max(hi - pitch, pitch - lo, 0.0)
    steps = int(math.floor(reach / res + 1e-9))
    if 2 * steps + 1 > MAX_SEARCH_PITCHES:
        raise ConfigError(f"the search would try more than {MAX_SEARCH_PITCHES} pitches", key="resolution",
                          value=resolution)
    k = np.arange(1, steps + 1, dtype=float) * res
    order = np.empty(2 * steps + 1)
    order[0] = pitch
    order[1::2] = pitch + k
    order[2::2] = pitch - k
    eps = 1e-9 * max(1.0, abs(lo), abs(hi))
    return order[(order >= lo - eps) & (order <= hi + eps)]


def _check_range(pitch_range: tuple[float, float] | list[float]) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in pitch_range)
    except (TypeError, ValueError):
        raise ConfigError("pitch_range must be two numbers [min, max] in degrees", key="pitch_range",
                          value=pitch_range) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ConfigError("pitch_range must be finite with min <= max (absolute bounds, degrees)",
                          key="pitch_range", value=[lo, hi])
    return lo, hi


@dataclass(frozen=True)
class SearchGrid:
    """The search's pitches (read-only, in search order) and, for the closed form, their grid steps:
    ``pitches[index[m]] == pitch + m * resolution`` for each step m kept, m in [m_min, m_max]."""

    pitch: float
    resolution: float
    pitches: np.ndarray
    m_min: int
    m_max: int
    index: dict[int, int]
    values: tuple[float, ...] = ()  # the pitches as plain floats


@lru_cache(maxsize=64)
def _grid(pitch, pitch_range: tuple[float, float], resolution) -> SearchGrid:
    pitches = search_pitches(pitch, pitch_range, resolution)
    pitches.flags.writeable = False
    n = len(pitches)
    # search_pitches lays out steps 0, +1, -1, +2, -2, ... and drops those outside the range (the same
    # steps on both ends of the order, so the kept ones are consecutive in m); recover each kept step.
    lo, hi = _check_range(pitch_range)
    p, res = float(pitch), float(resolution)
    steps = int(math.floor(max(hi - p, p - lo, 0.0) / res + 1e-9))
    eps = 1e-9 * max(1.0, abs(lo), abs(hi))
    ms = [m for m in [0] + [s * j for j in range(1, steps + 1) for s in (1, -1)]
          if lo - eps <= (p + float(m) * res if m >= 0 else p - float(-m) * res) <= hi + eps]
    values = tuple(pitches.tolist())
    if len(ms) != n:  # cannot happen; the closed form is then simply not used
        return SearchGrid(p, res, pitches, 1, 0, {}, values)
    index = {m: k for k, m in enumerate(ms)}
    return SearchGrid(p, res, pitches, min(ms) if ms else 1, max(ms) if ms else 0, index, values)


def search_grid(pitch: float, pitch_range: tuple[float, float] | list[float], resolution: float) -> SearchGrid:
    """:func:`search_pitches` with the steps the closed form needs, kept per distinct search (apps repeat a
    handful of them)."""
    last = _LAST
    if pitch is last[0] and pitch_range is last[1] and resolution is last[2]:  # the same objects as last time
        return last[3]
    if type(pitch_range) in (tuple, list):  # a search seen before: its arguments were checked then
        try:
            grid = _GRIDS[(pitch, *pitch_range, resolution)]
        except (KeyError, TypeError):
            pass
        else:
            _remember(pitch, pitch_range, resolution, grid)
            return grid
    lo, hi = _check_range(pitch_range)
    try:
        grid = _grid(pitch, (lo, hi), resolution)
    except TypeError:  # an unhashable argument: no cache (search_pitches says what is wrong with it)
        return _grid.__wrapped__(pitch, (lo, hi), resolution)
    if len(_GRIDS) >= 256:
        _GRIDS.clear()
    _GRIDS[(pitch, lo, hi, resolution)] = grid
    _remember(pitch, pitch_range, resolution, grid)
    return grid


# search_grid's answers by its arguments as given (lists of bounds unpacked), ahead of their checks
_GRIDS: dict[tuple, SearchGrid] = {}
_NUMBERS = (float, int)


def _remember(pitch, pitch_range, resolution, grid: SearchGrid) -> None:
    """Keep the arguments of the last search for an identity check, when none of them can change: numbers and a
    tuple of numbers (apps pass the same constants on every call)."""
    global _LAST
    if (type(pitch) in _NUMBERS and type(resolution) in _NUMBERS and type(pitch_range) is tuple
            and all(type(v) in _NUMBERS for v in pitch_range)):
        _LAST = (pitch, pitch_range, resolution, grid)


# the last search's arguments (the objects themselves, held so that their identities stay theirs) and its grid
_LAST: tuple = (object(), object(), object(), None)



def arc_step_by_turns(theta0: float, A: float, B: float, d: float, m_min: int, m_max: int) -> int | None:
    """The kept step m in [m_min, m_max], first in search order (0, +1, -1, +2, -2, ...), with
    ``theta0 + m * d`` on one of the arcs [-A, A] (B <= 0) or [-A, -B] and [B, A] (degrees, modulo 360); None when
    there is none. On each arc and each turn k the steps a..b that land on it, the one of them first in the order
    (its rank there: 2m - 1 for m > 0, -2m otherwise)."""
    lo_t, hi_t = theta0 + m_min * d, theta0 + m_max * d
    m, best_rank = None, 0
    for c_lo, c_hi in ((-A, A),) if B <= 0.0 else ((-A, -B), (B, A)):
        for k in range(math.ceil((lo_t - c_hi) / 360.0), math.floor((hi_t - c_lo) / 360.0) + 1):
            a = math.ceil((c_lo + 360.0 * k - theta0) / d)
            b = math.floor((c_hi + 360.0 * k - theta0) / d)
            if a < m_min:
                a = m_min
            if b > m_max:
                b = m_max
            if a > b:
                continue
            n = 0 if a <= 0 <= b else (a if a > 0 else b)
            rank = 2 * n - 1 if n > 0 else -2 * n
            if m is None or rank < best_rank:
                m, best_rank = n, rank
    return m


def nearest_arc_step(theta0: float, A: float, B: float, d: float, m_min: int, m_max: int) -> int | None:
    """:func:`arc_step_by_turns` for the usual search (step 0, the requested pitch, kept), when it is quick to
    tell, else None. The arcs are widened by margins far above these floats' rounding, so a step found here and
    one found there differ only where a step lies within rounding of a widened arc's end, which no reachable
    pitch does (either is then the first reachable one, or has no solution and the batch search answers).

    theta0 turned by whole turns into [-180, 180) is on an arc (step 0), or in the gap around 0 (-B, B) or the
    one around 180 (A, 360 - A): the first step up is the first at or past the gap's top, the first down the
    first at or below its bottom, provided each lands on the arc beyond (not past it, as a step wider than an
    arc could: None)."""
    if not m_min <= 0 <= m_max:
        return None
    u = theta0 - 360.0 * math.floor((theta0 + 180.0) / 360.0)
    if B > 0.0 and -B < u < B:  # the gap around 0, between the arcs [-A, -B] and [B, A] (one arc past 180)
        g_lo, g_hi = -B, B
        s_dn, e_up = (-A, A) if A < 180.0 else (B - 360.0, 360.0 - B)
    elif A < 180.0 and u > A:  # the gap around 180, above it
        g_lo, g_hi = A, 360.0 - A
        s_dn, e_up = (B, 360.0 - B) if B > 0.0 else (-A, 360.0 + A)
    elif A < 180.0 and u < -A:  # and below it
        g_lo, g_hi = A - 360.0, -A
        s_dn, e_up = (B - 360.0, -B) if B > 0.0 else (-A - 360.0, A)
    else:
        return 0
    up = math.ceil((g_hi - u) / d)
    down = math.floor((g_lo - u) / d)
    if up <= m_max:
        if not u + up * d <= e_up:
            return None
        if down < m_min or 2 * up - 1 < -2 * down:
            return up
    if down < m_min or not u + down * d >= s_dn:
        return None
    return down


def first_clear_pitch(position: tuple[float, float, float], roll: float, grid: SearchGrid, profile: RobotProfile,
                      table_z: float) -> tuple[int, list[tuple[float, ...]]] | None:
    """(index of the winning pitch in ``grid.pitches``, its solutions in degrees, elbow up first) when the
    first reachable pitch has solutions that are all provably clear; else None (run the batch search)."""
    return closed_form_search(profile)(position, roll, grid, table_z)


def closed_form_search(profile: RobotProfile) -> Callable:
    """:func:`first_clear_pitch` for one arm as ``search(position, roll, grid, table_z)``, built once."""
    hit = _SEARCHES.get(id(profile))
    if hit is None or hit[0] is not profile:
        hit = _SEARCHES[id(profile)] = (profile, _closed_form_search(profile))
    return hit[1]


_SEARCHES: dict[int, tuple[RobotProfile, Callable]] = {}


def _closed_form_search(profile: RobotProfile) -> Callable:
    solve = closed_form_solver(profile)

    def search(position, roll, grid, table_z):
        x, y, z = position
        found = solve(x, y, z, roll, grid, table_z)
        if found is None:
            return None
        i, t1, t5, g2, g3, g4, h2, h3, h4 = found
        sols = [(t1, g2, g3, g4, t5)]
        if h2 is not None:
            sols.append((t1, h2, h3, h4, t5))
        return i, sols

    return search


def closed_form_solver(profile: RobotProfile) -> Callable:
    """The closed-form search for one arm, built once, as ``solve(x, y, z, roll, grid, table_z)``: None, or the
    winning pitch's index and its one or two solutions as one flat tuple ``(i, t1, t5, g2, g3, g4, h2, h3, h4)``
    (degrees; base yaw and roll shared, ``g`` the first solution's shoulder, elbow and wrist, ``h`` the second's
    or None). Flat, because set_pose_target unpacks it once per target."""
    hit = _SOLVERS.get(id(profile))
    if hit is None or hit[0] is not profile:
        hit = _SOLVERS[id(profile)] = (profile, _closed_form_solver(profile))
    return hit[1]


_SOLVERS: dict[int, tuple[RobotProfile, Callable]] = {}


def _closed_form_solver(profile: RobotProfile) -> Callable:
    """closed_form_solver for one arm, its numbers gathered once: the search calls it once per target, where
    looking them up on the profile would cost as much as the arithmetic. The IK at the pitch found is
    :func:`armsight.robot.ik.ik_batch` followed by ``IKBatch.solutions_at``, in plain floats with the same
    operations (numpy's arccos and arctan2 where the batch uses them), so its answers are the batch's."""
    L = profile.links
    L1, L2, Lt, h = L.link1, L.link2, L.tool_length, L.base_height
    c = arm_constants(profile)
    tol = LIMIT_TOLERANCE_DEG
    j1, j5 = profile.joints[0], profile.joints[4]
    b_lo, b_hi, r_lo, r_hi = j1.lower_deg - tol, j1.upper_deg + tol, j5.lower_deg - tol, j5.upper_deg + tol
    lo1, w1 = c.lower_rad[1], c.width_rad[1]
    lo2, w2 = c.lower_rad[2], c.width_rad[2]
    lo3, w3 = c.lower_rad[3], c.width_rad[3]
    d2, d3, d4 = c.lower_t[1], c.lower_t[2], c.lower_t[3]
    wrap3 = c.elbow_needs_wrap
    equal_links = L1 == L2
    k3 = 0.5 / (L1 * L2)
    ll = L1 * L1 + L2 * L2
    half_pi = 0.5 * math.pi
    lt2, two_lt, span = Lt * Lt, 2.0 * Lt, (1.0 + _COS_SLACK) / k3
    clear = plane_check(profile)
    atan2, hypot, acos = math.atan2, math.hypot, math.acos
    cos, sin, floor, copysign, sqrt = math.cos, math.sin, math.floor, math.copysign, math.sqrt
    np_arccos, np_arctan2 = np.arccos, np.arctan2
    two_pi, inv_two_pi = _TWO_PI, _INV_TWO_PI
    # math.degrees and math.radians are these products (the same numbers), without a call each
    r2d, d2r = 180.0 / math.pi, math.pi / 180.0
    hi2 = lo2 + w2
    # Shortcuts for an angle already inside its window (a whole-turn shift of 0, which the wrap then leaves as it
    # is); they need windows narrower than a turn, as every JetArm joint's is.
    narrow = b_hi - b_lo < 359.0 and max(w1, w3) < 6.2
    u2, u3, u4 = d2 + 359.0, d3 + 359.0, d4 + 359.0  # g in [d, u]: wrapped into [d, d + 360) it stays g
    last_roll: tuple = (object(), 0.0, 0.0)  # the last roll (the object itself), its t5 and t5 in radians

    def solve(x, y, z, roll, grid, table_z):
        nonlocal last_roll
        index = grid.index
        if not index:
            return None
        # the base yaw and the roll as armsight.robot.ik._base_scalar
        t1 = atan2(y, x) * r2d
        r = hypot(x, y)
        if narrow and b_lo <= t1 <= b_hi:
            pass  # the wrap leaves it, and it is inside the limits
        else:
            if not (b_lo <= t1 <= b_hi):
                t1, r = t1 - copysign(180.0, t1), -r
            t1 -= 360.0 * floor((t1 - b_lo) / 360.0)
            if not b_lo <= t1 <= b_hi:
                return None
        lr = last_roll
        if roll is lr[0]:
            t5, rt5 = lr[1], lr[2]
        else:
            t5 = roll - 360.0 * floor((roll - r_lo) / 360.0)
            if not r_lo <= t5 <= r_hi:
                return None
            rt5 = t5 * d2r
            last_roll = (roll, t5, rt5)
        zr = z - h
        R = hypot(r, zr)
        if R < 1e-9:
            return None
        # c3 = (|W|^2 - L1^2 - L2^2) / (2 L1 L2) within [-1 - slack, 1 + slack], |W|^2 = R^2 + Lt^2 - 2 Lt R cos th
        base = R * R + lt2 - ll
        cos_lo = (base - span) / (two_lt * R) - _ARC_COS_MARGIN  # cos th >= cos_lo
        cos_hi = (base + span) / (two_lt * R) + _ARC_COS_MARGIN  # cos th <= cos_hi
        if cos_lo > 1.0 or cos_hi < -1.0:
            return None  # nothing in reach: the batch search says so, with its reason
        A = 180.0 + _ARC_DEG_MARGIN if cos_lo <= -1.0 else acos(cos_lo) * r2d + _ARC_DEG_MARGIN
        B = 0.0 if cos_hi >= 1.0 else acos(cos_hi) * r2d - _ARC_DEG_MARGIN
        # r cos p - zr sin p = R cos(p + delta)
        theta0 = grid.pitch + atan2(zr, r) * r2d
        m = nearest_arc_step(theta0, A, B, grid.resolution, grid.m_min, grid.m_max)
        if m is None:
            m = arc_step_by_turns(theta0, A, B, grid.resolution, grid.m_min, grid.m_max)
            if m is None:
                return None
        i = index[m]
        pr = grid.values[i] * d2r
        # ik_batch at this one pitch
        cp, sp = cos(pr), sin(pr)
        rw = r - Lt * cp
        zw = zr + Lt * sp
        c3 = (rw * rw + zw * zw - ll) * k3
        if not abs(c3) <= 1.0 + _COS_SLACK:
            return None
        if c3 > 1.0:
            c3 = 1.0
        elif c3 < -1.0:
            c3 = -1.0
        q = float(np_arccos(c3))
        beta = 0.5 * q if equal_links else float(np_arctan2(L2 * sqrt(1.0 - c3 * c3), L1 + L2 * c3))
        phi = float(np_arctan2(zw, rw))
        pb = pr - half_pi
        # the branches t3 = sign * q, a2 = phi + sign * beta for sign +1 (elbow up), then -1 (the same numbers, no
        # products), each written out: the shoulder's window, the elbow's, the wrist's (as ik_batch's _in_window),
        # then the angles in degrees wrapped into their windows (as _wrap)
        a2 = phi + beta
        t4 = pb + a2 - q
        t2 = -a2
        w = t2 - lo1
        if not (narrow and 0.0 <= w <= w1):
            w -= two_pi * floor(w * inv_two_pi)
            up = w <= w1
        else:
            up = True
        if up:
            if wrap3:
                w = q - lo2
                w -= two_pi * floor(w * inv_two_pi)
                up = w <= w2
            else:
                up = lo2 <= q <= hi2
        if up:
            w = t4 - lo3
            if not (narrow and 0.0 <= w <= w3):
                w -= two_pi * floor(w * inv_two_pi)
                up = w <= w3
        if up:
            g2, g3, g4 = t2 * r2d, q * r2d, t4 * r2d
            if not d2 <= g2 <= u2:
                g2 -= 360.0 * floor((g2 - d2) / 360.0)
            if not d3 <= g3 <= u3:
                g3 -= 360.0 * floor((g3 - d3) / 360.0)
            if not d4 <= g4 <= u4:
                g4 -= 360.0 * floor((g4 - d4) / 360.0)
            a2u = a2
        t3 = -q
        a2 = phi - beta
        t4 = pb + a2 - t3
        t2 = -a2
        w = t2 - lo1
        if not (narrow and 0.0 <= w <= w1):
            w -= two_pi * floor(w * inv_two_pi)
            down = w <= w1
        else:
            down = True
        if down:
            if wrap3:
                w = t3 - lo2
                w -= two_pi * floor(w * inv_two_pi)
                down = w <= w2
            else:
                down = lo2 <= t3 <= hi2
        if down:
            w = t4 - lo3
            if not (narrow and 0.0 <= w <= w3):
                w -= two_pi * floor(w * inv_two_pi)
                down = w <= w3
        if down:
            h2, h3, h4 = t2 * r2d, t3 * r2d, t4 * r2d
            if not d2 <= h2 <= u2:
                h2 -= 360.0 * floor((h2 - d2) / 360.0)
            if not d3 <= h3 <= u3:
                h3 -= 360.0 * floor((h3 - d3) / 360.0)
            if not d4 <= h4 <= u4:
                h4 -= 360.0 * floor((h4 - d4) / 360.0)
            if up:
                if not clear(r, z, cp, sp, rt5, ((a2u, a2u - q), (a2, a2 - t3)), table_z):
                    return None
                return i, t1, t5, g2, g3, g4, h2, h3, h4
            if not clear(r, z, cp, sp, rt5, ((a2, a2 - t3),), table_z):
                return None
            return i, t1, t5, h2, h3, h4, None, None, None
        if not up or not clear(r, z, cp, sp, rt5, ((a2u, a2u - q),), table_z):
            return None
        return i, t1, t5, g2, g3, g4, None, None, None

    return solve
