"""Where the arm can pick: reachability of table points under the pose-target search, and a top-view map.

A point is pickable when :func:`armsight.robot.pose_target.set_pose_target` would find a solution for it
(requested pitch, pitch range, resolution): some pitch of the search has an in-limit IK solution whose arm hits
neither the table, the base nor itself (:mod:`armsight.robot.collision`).

The map uses a symmetry of the arm: apart from the base joint, nothing depends on the yaw, and the base
joint is always inside its limits after the fold-over rule. So reachability at height z depends only on the
signed horizontal distance (negative beyond the base limit, where the arm folds over the top); the map is
computed once along that line and swept round.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from armsight.config.catalogue import Catalogue
from armsight.geometry.work_area import WORK_AREA_CENTRE, WORK_AREA_SIZE
from armsight.robot.collision import NONE, collision_codes
from armsight.robot.ik import ik_batch
from armsight.robot.pose_target import TABLE_Z, search_pitches
from armsight.robot.profile import LIMIT_TOLERANCE_DEG, RobotProfile

PICK_Z = 0.015  # a 3 cm cube's centre, where the fingers close

# Region classes of the map
UNREACHABLE_OUT_OF_REACH = 0
UNREACHABLE_JOINT_LIMIT = 1
AT_REQUESTED_PITCH = 2
AT_OTHER_PITCH = 3
UNREACHABLE_COLLISION = 4

_CHUNK = 4096  # points per IK evaluation: bounds memory to a few tens of MB at 181 pitches


def _defaults(profile: RobotProfile, pitch: float | None,
              pitch_range: tuple[float, float] | None) -> tuple[float, tuple[float, float]]:
    return (profile.poses.pick_pitch_deg if pitch is None else float(pitch),
            tuple(profile.poses.pitch_range_deg) if pitch_range is None else tuple(pitch_range))


def search_outcome(points: np.ndarray, pitch: float | None = None, pitch_range: tuple[float, float] | None = None,
                   resolution: float = 1.0, *, profile: RobotProfile,
                   table_z: float = TABLE_Z) -> tuple[np.ndarray, np.ndarray]:
    """For points (..., 3): the pitch the search would find (NaN when none) and the region class."""
    pitch, pitch_range = _defaults(profile, pitch, pitch_range)
    pitches = search_pitches(pitch, pitch_range, resolution)
    pts = np.asarray(points, dtype=float)
    flat = pts.reshape(-1, 3)
    found = np.full(len(flat), np.nan)
    cls = np.full(len(flat), UNREACHABLE_OUT_OF_REACH, dtype=np.int8)
    for s in range(0, len(flat), _CHUNK):
        chunk = flat[s:s + _CHUNK]
        b = ik_batch(chunk[:, None, :], pitches[None, :], 0.0, profile=profile)
        has = b.any_valid & (chunk[:, 2] >= table_z)[:, None]
        collided = has.any(axis=1)
        has = _without_collisions(b, has, profile, table_z)
        any_ = has.any(axis=1)
        collided &= ~any_
        first = np.argmax(has, axis=1)
        found[s:s + len(chunk)] = np.where(any_, pitches[first], np.nan)
        c = np.where(b.reachable.any(axis=1) & (chunk[:, 2] >= table_z), UNREACHABLE_JOINT_LIMIT,
                     UNREACHABLE_OUT_OF_REACH)
        c = np.where(collided, UNREACHABLE_COLLISION, c)
        c = np.where(any_, np.where(first == 0, AT_REQUESTED_PITCH, AT_OTHER_PITCH), c)
        cls[s:s + len(chunk)] = c
    return found.reshape(pts.shape[:-1]), cls.reshape(pts.shape[:-1])


def _without_collisions(b, has: np.ndarray, profile: RobotProfile, table_z: float) -> np.ndarray:
    """``has`` (points, pitches) with the pitches whose every valid solution collides cleared, as far as the
    search looks: each point's first remaining pitch is checked until one is clear or none is left."""
    has = has.copy()
    valid = b.valid & has[..., None]
    pending = np.flatnonzero(has.any(axis=1))
    while pending.size:
        cur = np.argmax(has[pending], axis=1)
        angles = b.angles_deg[pending, cur]  # (m, 2, 5)
        clear = (valid[pending, cur] & (collision_codes(angles, profile, table_z) == NONE)).any(axis=1)
        has[pending[~clear], cur[~clear]] = False
        pending = pending[~clear]
        pending = pending[has[pending].any(axis=1)]
    return has


def pickable_mask(points: np.ndarray, pitch: float | None = None, pitch_range: tuple[float, float] | None = None,
                  resolution: float = 1.0, *, profile: RobotProfile, table_z: float = TABLE_Z) -> np.ndarray:
    """Boolean (...) over points (..., 3): the pose-target search finds a solution."""
    found, _ = search_outcome(points, pitch, pitch_range, resolution, profile=profile, table_z=table_z)
    return ~np.isnan(found)


def is_pickable(x: float, y: float, z: float, pitch_range: tuple[float, float] | None = None, *,
                pitch: float | None = None, resolution: float = 1.0, profile: RobotProfile) -> bool:
    """Whether the point (metres, world frame) is reachable by the pick search: requested pitch (default the
    apps' 80 degrees) inside ``pitch_range`` (absolute bounds, default [-90, 90]) at ``resolution``."""
    return bool(pickable_mask(np.array([x, y, z]), pitch, pitch_range, resolution, profile=profile))


def signed_reach(x: np.ndarray, y: np.ndarray, profile: RobotProfile) -> np.ndarray:
    """Horizontal distance from the base axis, negated where the base folds over (yaw beyond its limit)."""
    yaw = np.degrees(np.arctan2(y, x))
    j1 = profile.joints[0]
    inside = (yaw >= j1.lower_deg - LIMIT_TOLERANCE_DEG) & (yaw <= j1.upper_deg + LIMIT_TOLERANCE_DEG)
    r = np.hypot(x, y)
    return np.where(inside, r, -r)


@dataclass(frozen=True)
class WorkspaceMap:
    """A top view of the table: ``classes`` (h, w) region classes, ``found_pitch`` (h, w) degrees or NaN,
    pixel (row, col) centre at x = x_max - (row + 0.5) * m_per_px, y = y_max - (col + 0.5) * m_per_px."""

    classes: np.ndarray
    found_pitch: np.ndarray
    x_max: float
    y_max: float
    m_per_px: float
    z: float
    pitch: float
    pitch_range: tuple[float, float]
    resolution: float

    def pixel(self, x: float, y: float) -> tuple[int, int]:
        """(col, row) of a world point, for drawing."""
        return (int(round((self.y_max - y) / self.m_per_px - 0.5)), int(round((self.x_max - x) / self.m_per_px - 0.5)))

    def world(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.x_max - (rows + 0.5) * self.m_per_px, self.y_max - (cols + 0.5) * self.m_per_px


def workspace_map(z: float = PICK_Z, pitch: float | None = None, pitch_range: tuple[float, float] | None = None,
                  resolution: float = 1.0, half_extent: float = 0.45, m_per_px: float = 0.001,
                  *, profile: RobotProfile) -> WorkspaceMap:
    """Region classes over the square |x|, |y| <= half_extent at height z, via the radial symmetry."""
    pitch, pitch_range = _defaults(profile, pitch, pitch_range)
    n = int(round(2 * half_extent / m_per_px))
    r_max = half_extent * np.sqrt(2.0)
    r_line = np.arange(-r_max, r_max + m_per_px / 4, m_per_px / 4)  # 4x finer than the pixels
    line = np.stack([r_line, np.zeros_like(r_line), np.full_like(r_line, z)], axis=-1)
    found_line, cls_line = search_outcome(line, pitch, pitch_range, resolution, profile=profile)
    m = WorkspaceMap(np.empty(0), np.empty(0), half_extent, half_extent, m_per_px, z, pitch, pitch_range, resolution)
    rows, cols = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x, y = m.world(rows, cols)
    idx = np.clip(np.rint((signed_reach(x, y, profile) - r_line[0]) / (m_per_px / 4)).astype(int), 0, len(r_line) - 1)
    return WorkspaceMap(cls_line[idx], found_line[idx], half_extent, half_extent, m_per_px, z, pitch,
                        tuple(pitch_range), resolution)


# BGR colours of the drawing
_COLOURS = {
    UNREACHABLE_OUT_OF_REACH: (245, 245, 245),
    UNREACHABLE_JOINT_LIMIT: (200, 200, 245),
    AT_REQUESTED_PITCH: (150, 215, 150),
    AT_OTHER_PITCH: (140, 225, 245),
    UNREACHABLE_COLLISION: (190, 190, 190),
}
_LABELS = {
    UNREACHABLE_OUT_OF_REACH: "unreachable: out of reach",
    UNREACHABLE_JOINT_LIMIT: "unreachable: joint limits",
    AT_REQUESTED_PITCH: "pickable at the pick pitch",
    AT_OTHER_PITCH: "pickable at another pitch of the search",
    UNREACHABLE_COLLISION: "unreachable: the arm would hit the table, its base or itself",
}


def draw_workspace(m: WorkspaceMap, profile: RobotProfile, catalogue: Catalogue) -> tuple[np.ndarray, dict]:
    """The map as a BGR image with a metric grid, the work area, the catalogue's place positions (in their
    labels' colours) and a legend; and a summary (fractions of the work area, the place positions'
    reachability)."""
    h, w = m.classes.shape
    lut = np.zeros((len(_COLOURS), 3), dtype=np.uint8)
    for k, c in _COLOURS.items():
        lut[k] = c
    img = lut[m.classes]
    font = cv2.FONT_HERSHEY_SIMPLEX

    # metric grid: thin lines every 5 cm, labelled every 10 cm
    step = 0.05
    ticks = np.arange(-np.floor(m.x_max / step) * step, m.x_max + 1e-9, step)
    for t in ticks:
        major = abs(round(t / 0.1) * 0.1 - t) < 1e-9
        colour = (150, 150, 150) if major else (205, 205, 205)
        col, row = m.pixel(t, t)
        cv2.line(img, (0, row), (w - 1, row), colour, 1)
        cv2.line(img, (col, 0), (col, h - 1), colour, 1)
        if major and abs(t) > 1e-9:
            cv2.putText(img, f"x={t:+.1f}", (m.pixel(t, 0.0)[0] + 4, row - 4), font, 0.38, (90, 90, 90), 1,
                        cv2.LINE_AA)
            cv2.putText(img, f"y={t:+.1f}", (col + 3, m.pixel(0.0, 0.0)[1] + 14), font, 0.38, (90, 90, 90), 1,
                        cv2.LINE_AA)
    ox, oy = m.pixel(0.0, 0.0)
    cv2.line(img, (ox, 0), (ox, h - 1), (110, 110, 110), 1)
    cv2.line(img, (0, oy), (w - 1, oy), (110, 110, 110), 1)

    # base: the axis, and the yaw limits beyond which the arm folds over the top
    cv2.circle(img, (ox, oy), 9, (70, 70, 70), -1)
    j1 = profile.joints[0]
    for lim in (j1.lower_deg, j1.upper_deg):
        a = np.radians(lim)
        end = m.pixel(0.42 * np.cos(a), 0.42 * np.sin(a))
        cv2.line(img, (ox, oy), end, (120, 120, 120), 1, cv2.LINE_AA)
    cv2.putText(img, "base", (ox + 12, oy + 24), font, 0.45, (50, 50, 50), 1, cv2.LINE_AA)
    cv2.putText(img, "x (forward)", (ox + 6, 16), font, 0.45, (50, 50, 50), 1, cv2.LINE_AA)
    cv2.putText(img, "y (left)", (6, oy - 8), font, 0.45, (50, 50, 50), 1, cv2.LINE_AA)

    # work area
    cx, cy, _ = WORK_AREA_CENTRE
    sx, sy = WORK_AREA_SIZE
    p1 = m.pixel(cx + sx / 2, cy + sy / 2)
    p2 = m.pixel(cx - sx / 2, cy - sy / 2)
    cv2.rectangle(img, p1, p2, (20, 20, 20), 2)
    cv2.putText(img, "work area", (p1[0], p1[1] - 6), font, 0.45, (20, 20, 20), 1, cv2.LINE_AA)

    # place positions (3 cm squares), checked with the same search at their own height
    place_ok = {}
    half = catalogue.block_size / 2
    for block in catalogue.blocks:
        name, (x, y, z) = block.label, block.place
        ok = is_pickable(x, y, z, m.pitch_range, pitch=m.pitch, resolution=m.resolution, profile=profile)
        place_ok[name] = ok
        a = m.pixel(x + half, y + half)
        b = m.pixel(x - half, y - half)
        cv2.rectangle(img, a, b, block.draw_bgr, 2 if block.is_tag else -1)
        cv2.putText(img, name, (a[0], b[1] + 14), font, 0.4, (30, 30, 30), 1, cv2.LINE_AA)

    # work-area statistics from the map's own pixels
    rows, cols = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    x, y = m.world(rows, cols)
    inside = (np.abs(x - cx) <= sx / 2) & (np.abs(y - cy) <= sy / 2)
    area_cls = m.classes[inside]
    summary = {
        "z": m.z,
        "pitch_deg": m.pitch,
        "pitch_range_deg": list(m.pitch_range),
        "resolution_deg": m.resolution,
        "work_area_pickable_fraction": round(float(np.isin(area_cls, (AT_REQUESTED_PITCH, AT_OTHER_PITCH)).mean()), 4),
        "work_area_at_pick_pitch_fraction": round(float((area_cls == AT_REQUESTED_PITCH).mean()), 4),
        "place_positions_pickable": place_ok,
        "pickable_area_m2": round(float(np.isin(m.classes, (AT_REQUESTED_PITCH, AT_OTHER_PITCH)).sum())
                                  * m.m_per_px ** 2, 4),
    }

    # legend panel on the right; a small map is padded below so that the legend fits
    ph = max(h, 540)
    if ph > h:
        img = np.concatenate([img, np.full((ph - h, w, 3), 255, dtype=np.uint8)], axis=0)
    panel = np.full((ph, 330, 3), 255, dtype=np.uint8)
    y0 = 30
    cv2.putText(panel, "JetArm pick workspace", (12, y0), font, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    lines = [f"tool point at z = {m.z:.3f} m", f"requested pitch {m.pitch:g} deg",
             f"search range [{m.pitch_range[0]:g}, {m.pitch_range[1]:g}] at {m.resolution:g} deg",
             f"grid: 5 cm (labels every 10 cm), {m.m_per_px * 1000:g} mm / px"]
    for i, t in enumerate(lines):
        cv2.putText(panel, t, (12, y0 + 26 + 20 * i), font, 0.42, (40, 40, 40), 1, cv2.LINE_AA)
    y1 = y0 + 26 + 20 * len(lines) + 16
    for i, k in enumerate((AT_REQUESTED_PITCH, AT_OTHER_PITCH, UNREACHABLE_JOINT_LIMIT, UNREACHABLE_OUT_OF_REACH)):
        yy = y1 + 26 * i
        cv2.rectangle(panel, (12, yy - 12), (32, yy + 4), _COLOURS[k], -1)
        cv2.rectangle(panel, (12, yy - 12), (32, yy + 4), (120, 120, 120), 1)
        cv2.putText(panel, _LABELS[k], (40, yy), font, 0.42, (30, 30, 30), 1, cv2.LINE_AA)
    y2 = y1 + 26 * 4 + 10
    cv2.rectangle(panel, (12, y2 - 12), (32, y2 + 4), (20, 20, 20), 2)
    area = f"work area {WORK_AREA_SIZE[0]:g} x {WORK_AREA_SIZE[1]:g} m"
    cv2.putText(panel, area, (40, y2), font, 0.42, (30, 30, 30), 1, cv2.LINE_AA)
    cv2.rectangle(panel, (12, y2 + 14), (32, y2 + 30), catalogue.blocks[0].draw_bgr, -1)
    cv2.putText(panel, "place positions (colour / tag)", (40, y2 + 28), font, 0.42, (30, 30, 30), 1,
                cv2.LINE_AA)
    cv2.line(panel, (12, y2 + 50), (32, y2 + 50), (120, 120, 120), 1)
    cv2.putText(panel, "base yaw limits (fold-over beyond)", (40, y2 + 54), font, 0.42, (30, 30, 30), 1,
                cv2.LINE_AA)
    y3 = y2 + 90
    stats = [f"work area pickable: {100 * summary['work_area_pickable_fraction']:.1f} %",
             f"  at the pick pitch: {100 * summary['work_area_at_pick_pitch_fraction']:.1f} %"]
    stats += [f"place {n}: {'pickable' if ok else 'NOT pickable'}" for n, ok in place_ok.items()]
    for i, t in enumerate(stats):
        cv2.putText(panel, t, (12, y3 + 20 * i), font, 0.42, (30, 30, 30), 1, cv2.LINE_AA)
    return np.concatenate([img, panel], axis=1), summary
