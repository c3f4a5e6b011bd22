"""Where a parallel gripper may close on a block that lies among others: grasp selection from one camera view.

The vendor's rule: the gripper's footprint on the table (a rectangle along the fingers' travel, across it),
in pixels at the block, laid at the block's image angle and at +90 degrees; keep the orientation that touches
no neighbour's top face. Our additions, in order: the same footprint slid a few millimetres along the faces
it grips or turned a few degrees (the pads still close flat on the faces), then narrower openings (a gripper
opened less sweeps less). When every block is hemmed in, the least-touching grasp: the narrowest
footprint's orientation that overlaps its neighbours least.

Geometry comes from a :class:`PixelTable` (pixel -> table plane, table length -> pixels at a point; the
geometry's ``TableMapping`` is one), blocks from anything shaped like :class:`SeenBlock`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import cv2
import numpy as np

# Across the travel we use the fingers' width (22 mm pads, plus 1 mm each side) where the vendor has
# 0.015 m: a narrower footprint lets a pad's edge land on a neighbour's corner.
FINGER_WIDTH_M = 0.024
# Along the travel: first the vendor's 0.09 m with the gripper wide open, then (ours) the footprints of the
# narrower openings, 4, 3.6 and 3.4 cm between the fingers for a 3 cm cube.
WIDE_FOOTPRINT_M = 0.09
NARROW_FOOTPRINTS_M = (0.062, 0.054, 0.05)
# Between the fingers: wide open (pulse 200), and the narrower openings above.
WIDE_OPENING_M = 0.059
NARROW_OPENINGS_M = (0.040, 0.036, 0.034)
FINGER_THICK_M = 0.006
# A grasp turned off the block's faces needs the fingers to clear the block's own corners, which then reach
# farther along the closing axis (15 mm x (cos + sin) of the turn for a 3 cm cube): by at least this much.
OWN_CLEARANCE_M = 0.001
# (turn in degrees, slide in units of GRASP_SHIFT_M across the closing axis), in order of preference.
GRASP_VARIANTS: tuple[tuple[float, int], ...] = ((0.0, 0), (0.0, 1), (0.0, -1), (8.0, 0), (-8.0, 0))
GRASP_SHIFT_M = 0.004


class PixelTable(Protocol):
    """The pixel <-> table mapping grasp selection needs (at the view the blocks were seen from)."""

    def pixel_to_world(self, uv: np.ndarray | list, height: float = ...) -> np.ndarray: ...

    def pixel_length(self, length: float, at: np.ndarray | list) -> float: ...


class SeenBlock(Protocol):
    """A detected block: its top face in pixels and its centre on the table."""

    @property
    def center_px(self) -> tuple[float, float]: ...

    @property
    def angle_deg(self) -> float: ...  # the top face's image angle

    @property
    def corners_px(self) -> Sequence[tuple[float, float]]: ...

    @property
    def position(self) -> tuple[float, float, float] | None: ...  # block centre, world (m)


@dataclass(frozen=True)
class Footprint:
    along_m: float  # along the fingers' travel (their closing direction)
    across_m: float
    open_pulse: int | None  # the gripper's opening on the way down (None: wide open)
    opening_m: float = WIDE_OPENING_M  # between the fingers' pads at that opening


def footprints(narrow_open_pulses: Sequence[int]) -> tuple[Footprint, ...]:
    """The footprints in order of preference: wide open, then each narrower opening (pulses, as wide as
    NARROW_FOOTPRINTS_M)."""
    if len(narrow_open_pulses) != len(NARROW_FOOTPRINTS_M):
        raise ValueError(f"expected {len(NARROW_FOOTPRINTS_M)} narrow openings, got {len(narrow_open_pulses)}")
    return (Footprint(WIDE_FOOTPRINT_M, FINGER_WIDTH_M, None, WIDE_OPENING_M),
            *(Footprint(m, FINGER_WIDTH_M, int(p), w) for m, p, w in zip(NARROW_FOOTPRINTS_M, narrow_open_pulses,
                                                                           NARROW_OPENINGS_M, strict=True)))


@dataclass(frozen=True)
class GraspRules:
    footprints: tuple[Footprint, ...]
    block_size: float  # cube edge (m): the footprint is measured on the block's top face
    variants: tuple[tuple[float, int], ...] = GRASP_VARIANTS
    shift_m: float = GRASP_SHIFT_M
    # The pick's uncertainty (m): a footprint grown by this much on every side is tried first, so that a grasp
    # whose fingers clear the neighbours by less (a pad's edge a millimetre off a neighbour's corner, with a
    # calibrated arm's 1 to 2.5 mm of pick error) comes only after every grasp with room to spare.
    margin_m: float = 0.0


@dataclass(frozen=True)
class Grasp:
    finger_yaw: float  # world yaw of the fingers' closing direction, degrees
    open_pulse: int | None  # gripper opening on the way down (None: wide open)
    footprint: tuple[float, float]
    offset: tuple[float, float] = (0.0, 0.0)  # world shift of the grasp point from the block's centre (m)


@dataclass(frozen=True)
class GraspChoice:
    """What :func:`choose_grasp` picked: ``key`` of the block to pick (None: nothing to pick now)."""

    key: int | None
    grasp: Grasp | None
    blocked: tuple[int, ...]  # keys of the blocks with no free grasp, nearest the arm first
    forced: bool = False  # every block was hemmed in: the least-touching grasp


def world_yaw_of_image_direction(table: PixelTable, center_px: Sequence[float], angle_deg: float,
                                 height: float, step_px: float = 20.0) -> float:
    """World yaw (degrees) of the table direction that shows at ``angle_deg`` in the image there."""
    a = np.radians(angle_deg)
    c = np.asarray(center_px, dtype=float)
    pts = table.pixel_to_world(np.stack([c, c + step_px * np.array([np.cos(a), np.sin(a)])]), height)
    d = pts[1] - pts[0]
    return float(np.degrees(np.arctan2(d[1], d[0])))


def _top(block: SeenBlock, block_size: float) -> np.ndarray:
    assert block.position is not None
    x, y, z = block.position
    return np.array([x, y, z + block_size / 2])


def _overlap(a: np.ndarray, b: np.ndarray) -> float:
    area, _ = cv2.intersectConvexConvex(a.reshape(-1, 1, 2), b.reshape(-1, 1, 2))
    return float(area)


def _rect(center: Sequence[float], length: float, width: float, angle: float) -> np.ndarray:
    return cv2.boxPoints(((center[0], center[1]), (length, width), angle)).astype(np.float32)


def fingers_clear_own_block(block: SeenBlock, centre: np.ndarray, angle: float, fp: Footprint,
                             table: PixelTable, top: np.ndarray) -> bool:
    """The pads, coming down at ``centre`` closing along the image angle ``angle``, stay OWN_CLEARANCE_M
    off the block's own top face (a turned grasp with a narrow opening would land on its corners)."""
    if not block.corners_px:
        return True
    own = np.asarray(block.corners_px, dtype=np.float32)
    inner = table.pixel_length(fp.opening_m / 2 - OWN_CLEARANCE_M, top)
    thick = table.pixel_length(FINGER_THICK_M + OWN_CLEARANCE_M, top)
    width = table.pixel_length(fp.across_m, top)
    a = math.radians(angle)
    axis = np.array([math.cos(a), math.sin(a)])
    return all(_overlap(_rect(centre + side * (inner + thick / 2) * axis, thick, width, angle), own) <= 0.0
               for side in (-1.0, 1.0))


# A grasp that came down on something (the arm stopped short) rules out the grasps of its axis, within this
# many degrees, at its opening or wider: they sweep at least where it met something.
AVOID_AXIS_DEG = 20.0


def avoided(grasp: Grasp, avoid: Sequence[Grasp]) -> bool:
    """``grasp`` closes along the axis of one in ``avoid`` (either way round) and opens at least as wide."""
    for a in avoid:
        turn = abs((grasp.finger_yaw - a.finger_yaw + 90.0) % 180.0 - 90.0)
        if turn <= AVOID_AXIS_DEG and grasp.footprint[0] >= a.footprint[0] - 1e-9:
            return True
    return False


def free_grasp(block: SeenBlock, objects: Sequence[SeenBlock], table: PixelTable, rules: GraspRules,
               avoid: Sequence[Grasp] = ()) -> Grasp | None:
    """The first footprint, variant and orientation (the block's angle, then +90) whose rectangle touches
    no neighbour in ``objects`` (``block`` itself may be among them) and whose fingers clear the block's
    own corners; None when nothing is free. With ``rules.margin_m`` the rectangles grown by the margin on
    every side are tried first. Grasps :func:`avoided` by ``avoid`` (ones that met something) are left out."""
    margins = (rules.margin_m, 0.0) if rules.margin_m > 0.0 else (0.0,)
    for margin in margins:
        grasp = _free_grasp(block, objects, table, rules, avoid, margin)
        if grasp is not None:
            return grasp
    return None


def _free_grasp(block: SeenBlock, objects: Sequence[SeenBlock], table: PixelTable, rules: GraspRules,
                avoid: Sequence[Grasp], margin: float) -> Grasp | None:
    top = _top(block, rules.block_size)
    centre = np.asarray(block.center_px, dtype=float)
    shift_px = table.pixel_length(rules.shift_m, top)
    for fp in rules.footprints:
        length = table.pixel_length(fp.along_m + 2 * margin, top)
        width = table.pixel_length(fp.across_m + 2 * margin, top)
        neighbours = [np.asarray(n.corners_px, dtype=np.float32) for n in objects
                      if n is not block and n.corners_px and math.dist(n.center_px, block.center_px) < length]
        for turn, slide in rules.variants:
            for extra in (0.0, 90.0):
                angle = block.angle_deg + extra + turn
                a = math.radians(angle)
                c = centre + slide * shift_px * np.array([-math.sin(a), math.cos(a)])
                rect = _rect(c, length, width, angle)
                if any(_overlap(rect, n) > 0.0 for n in neighbours):
                    continue
                if turn and not fingers_clear_own_block(block, c, angle, fp, table, top):
                    continue
                # The footprint's long axis is the fingers' travel: their closing direction on the table.
                offset = (0.0, 0.0)
                if slide:
                    pw = table.pixel_to_world(np.stack([centre, c]), top[2])
                    offset = (float(pw[1, 0] - pw[0, 0]), float(pw[1, 1] - pw[0, 1]))
                grasp = Grasp(world_yaw_of_image_direction(table, tuple(c), angle, top[2]), fp.open_pulse,
                              (fp.along_m, fp.across_m), offset)
                if not avoided(grasp, avoid):
                    return grasp
    return None


def least_touching_grasp(block: SeenBlock, objects: Sequence[SeenBlock], table: PixelTable, rules: GraspRules,
                         avoid: Sequence[Grasp] = ()) -> tuple[float, Grasp]:
    """(overlap in px^2, grasp) of the narrowest footprint's orientation that overlaps neighbours least (one
    not :func:`avoided` when there is one)."""
    top = _top(block, rules.block_size)
    fp = rules.footprints[-1]
    length = table.pixel_length(fp.along_m, top)
    width = table.pixel_length(fp.across_m, top)
    best: tuple[tuple[bool, float], Grasp] | None = None
    for extra in (0.0, 90.0):
        angle = block.angle_deg + extra
        rect = _rect(block.center_px, length, width, angle)
        area = sum(_overlap(rect, np.asarray(n.corners_px, dtype=np.float32)) for n in objects
                   if n is not block and n.corners_px)
        grasp = Grasp(world_yaw_of_image_direction(table, block.center_px, angle, top[2]), fp.open_pulse,
                      (fp.along_m, fp.across_m))
        key = (avoided(grasp, avoid), area)
        if best is None or key < best[0]:
            best = (key, grasp)
    assert best is not None
    return best[0][1], best[1]


# The hemmed-in fallback's search: the grasp centre slid along the closing axis (to share a tight gap between
# the fingers' two sides), in these steps, and the clearance measured to this resolution.
CENTRE_SHIFTS_M = tuple(k * 0.0005 for k in range(-8, 9))
CLEARANCE_STEP_M = 0.00025
CLEARANCE_MAX_M = 0.004


def _pads_clearance(block: SeenBlock, others: Sequence[np.ndarray], centre: np.ndarray, angle: float,
                    fp: Footprint, table: PixelTable, top: np.ndarray) -> float:
    """The largest margin (m, up to CLEARANCE_MAX_M, -1 when none) by which both pads, coming down at
    ``centre`` closing along the image angle ``angle``, stay off the neighbours ``others`` and the block's own
    top face."""
    own = np.asarray(block.corners_px, dtype=np.float32) if block.corners_px else None
    a = math.radians(angle)
    axis = np.array([math.cos(a), math.sin(a)])
    best = -1.0
    for k in range(int(round(CLEARANCE_MAX_M / CLEARANCE_STEP_M)) + 1):
        m = k * CLEARANCE_STEP_M
        inner = table.pixel_length(fp.opening_m / 2 - m, top)
        thick = table.pixel_length(FINGER_THICK_M + 2 * m, top)
        width = table.pixel_length(fp.across_m + 2 * m, top)
        slabs = [_rect(centre + side * (inner + thick / 2) * axis, thick, width, angle) for side in (-1.0, 1.0)]
        if any(_overlap(r, n) > 0.0 for r in slabs for n in others):
            break
        if own is not None and any(_overlap(r, own) > 0.0 for r in slabs):
            break
        best = m
    return best


def roomiest_grasp(block: SeenBlock, objects: Sequence[SeenBlock], table: PixelTable, rules: GraspRules,
                   avoid: Sequence[Grasp] = ()) -> tuple[float, Grasp]:
    """For a hemmed-in block: (clearance in m, grasp) of the opening, orientation (the block's angle, +90)
    and grasp centre slid along the closing axis whose pads keep farthest off everything; the clearance is
    -1 when every one touches. Sliding lets the fingers share a tight gap on one side with room on the other:
    closing, they push the block away from the tight side. Grasps :func:`avoided` by ``avoid`` count as
    touching."""
    top = _top(block, rules.block_size)
    centre = np.asarray(block.center_px, dtype=float)
    others = [np.asarray(n.corners_px, dtype=np.float32) for n in objects if n is not block and n.corners_px]
    best: tuple[float, float, Grasp] | None = None
    for fp in rules.footprints:
        for extra in (0.0, 90.0):
            angle = block.angle_deg + extra
            a = math.radians(angle)
            axis = np.array([math.cos(a), math.sin(a)])
            for shift in CENTRE_SHIFTS_M:
                c = centre + table.pixel_length(shift, top) * axis if shift else centre
                m = _pads_clearance(block, others, c, angle, fp, table, top)
                if best is not None and (m, -abs(shift)) <= (best[0], best[1]):
                    continue
                offset = (0.0, 0.0)
                if shift:
                    pw = table.pixel_to_world(np.stack([centre, c]), top[2])
                    offset = (float(pw[1, 0] - pw[0, 0]), float(pw[1, 1] - pw[0, 1]))
                grasp = Grasp(world_yaw_of_image_direction(table, tuple(c), angle, top[2]), fp.open_pulse,
                              (fp.along_m, fp.across_m), offset)
                if avoided(grasp, avoid):
                    m = -1.0
                    if best is not None and (m, -abs(shift)) <= (best[0], best[1]):
                        continue
                best = (m, -abs(shift), grasp)
    assert best is not None
    return best[0], best[2]


def choose_grasp(candidates: Sequence[tuple[int, SeenBlock]], objects: Sequence[SeenBlock], table: PixelTable,
                 rules: GraspRules, force_when_hemmed: bool = False,
                 avoid: Mapping[int, Sequence[Grasp]] | None = None) -> GraspChoice:
    """Which of ``candidates`` ((key, block): the blocks ready to pick; ``key`` breaks ties) to pick, and how.

    Nearest the arm first (picking it never reaches over another block), the first with a free grasp. When
    none has one and ``force_when_hemmed`` (the caller knows no other block is still settling), the block
    whose roomiest grasp (:func:`roomiest_grasp`) keeps its fingers farthest off everything; when every
    one would touch, the block whose least-touching grasp overlaps its neighbours least. ``avoid``: by key,
    the grasps of that block that met something on an earlier try (:func:`avoided`).
    """
    avoid = avoid or {}
    ranked = sorted(candidates, key=lambda kb: (math.hypot(kb[1].position[0], kb[1].position[1]), kb[0]))
    blocked = []
    for key, block in ranked:
        grasp = free_grasp(block, objects, table, rules, avoid.get(key, ()))
        if grasp is not None:
            return GraspChoice(key, grasp, tuple(blocked))
        blocked.append(key)
    if ranked and force_when_hemmed:
        roomy = [(roomiest_grasp(b, objects, table, rules, avoid.get(k, ())), k) for k, b in ranked]
        (room, grasp), key = max(roomy, key=lambda t: (t[0][0], -t[1]))
        if room >= 0.0:
            return GraspChoice(key, grasp, tuple(blocked), forced=True)
        touching = [(least_touching_grasp(b, objects, table, rules, avoid.get(k, ())), k) for k, b in ranked]
        (_, grasp), key = min(touching, key=lambda t: (t[0][0], t[1]))
        return GraspChoice(key, grasp, tuple(blocked), forced=True)
    return GraspChoice(None, None, tuple(blocked))
