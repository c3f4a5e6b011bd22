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
(:func:`armsight.robot.collision.surely_clear`), :func:`first_clear_pitch` returns None and the caller runs the
full batch search, which gives the answer it always gave.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from armsight.errors import ConfigError
from armsight.robot.collision import surely_clear
from armsight.robot.ik import _TWO_PI, _base_scalar, arm_constants
from armsight.robot.profile import RobotProfile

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
    if len(ms) != n:  # cannot happen; the closed form is then simply not used
        return SearchGrid(p, res, pitches, 1, 0, {})
    index = {m: k for k, m in enumerate(ms)}
    return SearchGrid(p, res, pitches, min(ms) if ms else 1, max(ms) if ms else 0, index)


def search_grid(pitch: float, pitch_range: tuple[float, float] | list[float], resolution: float) -> SearchGrid:
    """:func:`search_pitches` with the steps the closed form needs, kept per distinct search (apps repeat a
    handful of them)."""
    lo, hi = _check_range(pitch_range)
    try:
        return _grid(pitch, (lo, hi), resolution)
    except TypeError:  # an unhashable argument: no cache (search_pitches says what is wrong with it)
        return _grid.__wrapped__(pitch, (lo, hi), resolution)


def _rank(m: int) -> int:
    """Position of step m in the unfiltered search order 0, +1, -1, +2, -2, ..."""
    return 2 * m - 1 if m > 0 else -2 * m


def _first_reachable_step(grid: SearchGrid, theta0: float, arcs: list[tuple[float, float]]) -> int | None:
    """The kept step m, first in search order, with ``theta0 + m * resolution`` on one of the arcs (degrees,
    modulo 360), or None."""
    d = grid.resolution
    m_min, m_max = grid.m_min, grid.m_max
    best = None
    for c_lo, c_hi in arcs:
        k0 = math.ceil((theta0 + m_min * d - c_hi) / 360.0)
        k1 = math.floor((theta0 + m_max * d - c_lo) / 360.0)
        for k in range(k0, k1 + 1):
            a = max(m_min, math.ceil((c_lo + 360.0 * k - theta0) / d))
            b = min(m_max, math.floor((c_hi + 360.0 * k - theta0) / d))
            if a > b:
                continue
            m = 0 if a <= 0 <= b else (a if a > 0 else b)
            if best is None or _rank(m) < _rank(best):
                best = m
    return best


def first_clear_pitch(position: tuple[float, float, float], roll: float, grid: SearchGrid, profile: RobotProfile,
                      table_z: float) -> tuple[int, list[tuple[float, ...]]] | None:
    """(index of the winning pitch in ``grid.pitches``, its solutions in degrees, elbow up first) when the
    first reachable pitch has solutions that are all provably clear; else None (run the batch search)."""
    if not grid.index:
        return None
    x, y, z = position
    t1, r, t5, _, base_ok = _base_scalar(x, y, roll, profile)
    if not base_ok:
        return None
    L = profile.links
    L1, L2, Lt = L.link1, L.link2, L.tool_length
    zr = z - L.base_height
    R = math.hypot(r, zr)
    if R < 1e-9:
        return None
    # c3 = (|W|^2 - L1^2 - L2^2) / (2 L1 L2) within [-1 - slack, 1 + slack], |W|^2 = R^2 + Lt^2 - 2 Lt R cos th
    k3 = 0.5 / (L1 * L2)
    base = R * R + Lt * Lt - (L1 * L1 + L2 * L2)
    cos_lo = (base - (1.0 + _COS_SLACK) / k3) / (2.0 * Lt * R) - _ARC_COS_MARGIN  # cos th >= cos_lo
    cos_hi = (base + (1.0 + _COS_SLACK) / k3) / (2.0 * Lt * R) + _ARC_COS_MARGIN  # cos th <= cos_hi
    if cos_lo > 1.0 or cos_hi < -1.0:
        return None  # nothing in reach: the batch search says so, with its reason
    A = 180.0 + _ARC_DEG_MARGIN if cos_lo <= -1.0 else math.degrees(math.acos(cos_lo)) + _ARC_DEG_MARGIN
    B = 0.0 if cos_hi >= 1.0 else math.degrees(math.acos(cos_hi)) - _ARC_DEG_MARGIN
    arcs = [(-A, A)] if B <= 0.0 else [(-A, -B), (B, A)]
    # r cos p - zr sin p = R cos(p + delta)
    theta0 = grid.pitch + math.degrees(math.atan2(zr, r))
    m = _first_reachable_step(grid, theta0, arcs)
    if m is None:
        return None
    i = grid.index[m]
    sols = _solutions_at_pitch(float(grid.pitches[i]), r, zr, t1, t5, profile)
    if not sols:
        return None
    for sol in sols:
        if not surely_clear(sol, profile, table_z):
            return None
    return i, sols


def _solutions_at_pitch(pitch_deg: float, r: float, zr: float, t1: float, t5: float,
                        profile: RobotProfile) -> list[tuple[float, ...]]:
    """ik_batch at one pitch followed by IKBatch.solutions_at, in plain floats with the same operations."""
    L = profile.links
    L1, L2, Lt = L.link1, L.link2, L.tool_length
    c = arm_constants(profile)
    pr = math.radians(pitch_deg)
    rw = r - Lt * math.cos(pr)
    zw = zr + Lt * math.sin(pr)
    c3 = (rw * rw + zw * zw - (L1 * L1 + L2 * L2)) * (0.5 / (L1 * L2))
    if not abs(c3) <= 1.0 + _COS_SLACK:
        return []
    c3 = max(min(c3, 1.0), -1.0)
    q = float(np.arccos(c3))
    beta = 0.5 * q if L1 == L2 else float(np.arctan2(L2 * math.sqrt(1.0 - c3 * c3), L1 + L2 * c3))
    phi = float(np.arctan2(zw, rw))
    lo1, w1 = c.lower_rad[1], c.width_rad[1]
    lo2, w2 = c.lower_rad[2], c.width_rad[2]
    lo3, w3 = c.lower_rad[3], c.width_rad[3]
    d2, d3, d4 = c.lower_t[1], c.lower_t[2], c.lower_t[3]
    out = []
    for sign in (1.0, -1.0):
        t3 = sign * q
        a2 = phi + sign * beta
        t4 = (pr - 0.5 * math.pi) + a2 - t3
        t2 = -a2
        w = t2 - lo1
        w -= _TWO_PI * math.floor(w * _INV_TWO_PI)
        if not w <= w1:
            continue
        if c.elbow_needs_wrap:
            w = t3 - lo2
            w -= _TWO_PI * math.floor(w * _INV_TWO_PI)
            if not w <= w2:
                continue
        elif not (t3 >= lo2 and t3 <= lo2 + w2):
            continue
        w = t4 - lo3
        w -= _TWO_PI * math.floor(w * _INV_TWO_PI)
        if not w <= w3:
            continue
        g2, g3, g4 = math.degrees(t2), math.degrees(t3), math.degrees(t4)
        out.append((t1, g2 - 360.0 * math.floor((g2 - d2) / 360.0), g3 - 360.0 * math.floor((g3 - d3) / 360.0),
                    g4 - 360.0 * math.floor((g4 - d4) / 360.0), t5))
    return out
