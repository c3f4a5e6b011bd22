"""Seeded scenario layouts: which blocks, where, at what yaw; and the options of a simulated run.

A layout is a pure function of its :class:`ScenarioConfig`: same seed, same scene, every time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armsight.config.catalogue import Catalogue, default_catalogue
from armsight.errors import ConfigError
from armsight.geometry.work_area import WORK_AREA_CENTRE, WORK_AREA_SIZE, in_work_area

FACE = "face"  # the moving target that is no block: a face on a billboard
# Blocks keep this far from the white area's edge and from each other (except touching pairs).
EDGE_MARGIN = 0.004
MIN_GAP = 0.004
# Crowded scenes (that the plain draw above cannot place) pack with these, comparing a few spots per block.
CROWDED_MARGIN = 0.003
CROWDED_GAP = 0.003
CROWDED_CANDIDATES = 6
# Touching pairs are laid this far apart so the solver starts without penetration.
TOUCH_GAP = 0.0002


def tag_id(label: str, catalogue: Catalogue) -> int:
    """tag36h11 id carried by a tag block (the catalogue's)."""
    if label not in catalogue.tag_labels:
        raise ConfigError("not a tag label", key="label", value=label)
    return catalogue.tag_ids[label]


@dataclass
class ScenarioConfig:
    seed: int = 0
    blocks: int = 6
    # The blocks' labels in order, e.g. ["red", "green", "blue", "tag1", "tag2", "tag3"]; when given, the scene
    # holds exactly these (``blocks`` is then ignored). None: a random mix of N, every label once before any
    # repeats.
    labels: list[str] | None = None
    touching_pairs: int = 0  # pairs of same-label blocks laid face to face
    calibration_tag: bool = False
    light_variation: bool = False
    shade_variation: bool = False
    sensor_noise: bool = False
    lens_distortion: bool = False
    moving_target: str | None = None  # a catalogue label or "face", on a scripted carrier
    overview_camera: bool = True
    # A flat chessboard plate on its own mocap body, posed with Workcell.set_board_pose (intrinsic calibration).
    chessboard: bool = False
    chessboard_pattern: tuple[int, int] = (9, 6)  # inner corners, cols x rows
    chessboard_square: float = 0.025  # square edge, metres
    # The block labels, colours and sizes (armsight.config.catalogue); None: the shipped catalogue.
    catalogue: Catalogue | None = None
    # How far the simulated arm, camera and scene stray from the model (armsight.sim.realism): nominal,
    # realistic or harsh, the errors drawn from ``seed``.
    realism: str = "nominal"
    # The seed of the arm's and the camera's errors when it is not ``seed`` (the room's look stays ``seed``'s):
    # one arm seen in several scenes, as the calibration scenes and the scene they calibrate for share it.
    arm_seed: int | None = None

    @property
    def cat(self) -> Catalogue:
        return self.catalogue if self.catalogue is not None else default_catalogue()

    def validate(self) -> None:
        if self.realism not in ("nominal", "realistic", "harsh"):
            raise ConfigError("unknown realism level; use nominal, realistic or harsh", key="realism",
                              value=self.realism)
        labels = self.cat.labels
        if self.labels is None and not (0 <= self.blocks <= 12):
            raise ConfigError("blocks must be 0..12", key="blocks", value=self.blocks)
        if self.labels is not None:
            for lab in self.labels:
                if lab not in labels:
                    raise ConfigError(f"unknown block label; use one of {', '.join(labels)}", key="labels",
                                      value=lab)
        if self.touching_pairs < 0:
            raise ConfigError("touching_pairs must be >= 0", key="touching_pairs", value=self.touching_pairs)
        targets = (*labels, FACE)
        if self.moving_target is not None and self.moving_target not in targets:
            raise ConfigError(f"unknown moving target; use one of {', '.join(targets)}",
                              key="moving_target", value=self.moving_target)
        if self.chessboard:
            cols, rows = self.chessboard_pattern
            if cols < 2 or rows < 2 or not 0 < self.chessboard_square <= 0.1:
                raise ConfigError("a chessboard needs at least 2x2 inner corners and squares of 0..0.1 m",
                                  key="chessboard_pattern/chessboard_square",
                                  value=(self.chessboard_pattern, self.chessboard_square))


@dataclass(frozen=True)
class BlockPlacement:
    name: str
    label: str
    position: tuple[float, float, float]  # centre of the cube, world frame
    yaw_deg: float


def _square(cx: float, cy: float, yaw_rad: float, half: float) -> np.ndarray:
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    corners = np.array([[half, half], [-half, half], [-half, -half], [half, -half]])
    R = np.array([[c, -s], [s, c]])
    return corners @ R.T + np.array([cx, cy])


def _separated(a: np.ndarray, b: np.ndarray, gap: float) -> bool:
    """Separating-axis test for two convex polygons, each (4, 2): true when apart by at least ``gap``."""
    for poly in (a, b):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            n = np.array([-edge[1], edge[0]])
            n /= np.linalg.norm(n)
            pa, pb = a @ n, b @ n
            if pa.max() + gap <= pb.min() or pb.max() + gap <= pa.min():
                return True
    return False


def _collides(poly: np.ndarray, centre: tuple[float, float],
              placed: dict[int, tuple[float, float, float, np.ndarray]], size: float, gap: float = MIN_GAP) -> bool:
    circum = size / 2 * math.sqrt(2.0)
    for qx, qy, _, qpoly in placed.values():
        dist = math.hypot(centre[0] - qx, centre[1] - qy)
        if dist >= 2 * circum + gap:
            continue  # far apart whatever the yaws
        if dist < size + gap or not _separated(poly, qpoly, gap):
            return True
    return False


def _yaw_for(is_tag: bool, rng: np.random.Generator, spread: float | None = None) -> float:
    # A plain cube looks the same every 90 degrees, so its yaw is drawn (and reported) in [-45, 45); a tag
    # block's tag makes the full turn meaningful. A spread keeps yaws that close to a quarter turn.
    if spread is None:
        return float(rng.uniform(-45.0, 45.0) if not is_tag else rng.uniform(-180.0, 180.0))
    base = 0.0 if not is_tag else 90.0 * int(rng.integers(-2, 2))
    return float((base + rng.uniform(-spread, spread) + 180.0) % 360.0 - 180.0)


def _choose_labels(cfg: ScenarioConfig, rng: np.random.Generator) -> tuple[list[str], list[tuple[int, int]]]:
    """The labels in order and the index pairs that must touch."""
    k = cfg.touching_pairs
    if cfg.labels is not None:
        labels = list(cfg.labels)
        pairs: list[tuple[int, int]] = []
        used: set[int] = set()
        for i in range(len(labels)):
            if len(pairs) == k:
                break
            if i in used:
                continue
            for j in range(i + 1, len(labels)):
                if j not in used and labels[j] == labels[i]:
                    pairs.append((i, j))
                    used.update((i, j))
                    break
        if len(pairs) < k:
            raise ConfigError("touching pairs need two blocks of the same label each", key="touching_pairs",
                              value=k)
        return labels, pairs
    n = cfg.blocks
    if 2 * k > n:
        raise ConfigError("touching_pairs needs 2 blocks per pair", key="touching_pairs", value=k)
    labels = []
    pairs = []
    every = cfg.cat.labels
    for _ in range(k):
        lab = str(rng.choice(every))
        pairs.append((len(labels), len(labels) + 1))
        labels += [lab, lab]
    rest = n - 2 * k
    first = list(rng.permutation(every))[: min(rest, len(every))]
    more = [str(rng.choice(every)) for _ in range(rest - len(first))]
    labels += [str(x) for x in first] + more
    return labels, pairs


def layout_blocks(cfg: ScenarioConfig, restarts: int = 40, crowded_restarts: int = 8,
                  tries_per_block: int = 400) -> list[BlockPlacement]:
    """Random non-overlapping placements fully inside the white work area, seeded by ``cfg.seed``."""
    cfg.validate()
    rng = np.random.default_rng(cfg.seed)
    labels, pairs = _choose_labels(cfg, rng)
    cat = cfg.cat
    tags = [cat[lab].is_tag for lab in labels]
    size = cat.block_size
    placed = None
    for attempt in range(restarts + crowded_restarts):
        # Greedy placement can paint itself into a corner; then start over (still from the same stream).
        # Crowded scenes pack only with yaws near a quarter turn, tighter gaps and a choice of spots.
        crowded = attempt >= restarts
        placed = _try_layout(tags, size, pairs, rng, tries_per_block, spread=12.0 if crowded else None,
                             candidates=CROWDED_CANDIDATES if crowded else 1,
                             gap=CROWDED_GAP if crowded else MIN_GAP,
                             margin=CROWDED_MARGIN if crowded else EDGE_MARGIN)
        if placed is not None:
            break
    if placed is None:
        # Still jammed (9 or more blocks): one block per cell of a grid over the area, jittered.
        placed = _grid_layout(tags, size, pairs, rng)
    half = size / 2
    return [BlockPlacement(name=f"block{i}_{lab}", label=lab, position=(placed[i][0], placed[i][1], half),
                           yaw_deg=placed[i][2]) for i, lab in enumerate(labels)]


def _inside_rect(poly: np.ndarray, x0: float, x1: float, y0: float, y1: float) -> bool:
    return bool(np.all(poly[:, 0] >= x0) and np.all(poly[:, 0] <= x1) and np.all(poly[:, 1] >= y0)
                and np.all(poly[:, 1] <= y1))


def _grid_layout(tags: list[bool], size: float, pairs: list[tuple[int, int]], rng: np.random.Generator,
                 nx: int = 3, ny: int = 4) -> dict[int, tuple[float, float, float, np.ndarray]]:
    """Blocks in the cells of an nx x ny grid (a touching pair spans two neighbouring cells); no two cells
    overlap, so neither do the blocks."""
    partner = {i: j for i, j in pairs}
    in_pair_second = {j for _, j in pairs}
    half = size / 2
    cx, cy, _ = WORK_AREA_CENTRE
    x_lo, y_lo = cx - WORK_AREA_SIZE[0] / 2 + CROWDED_MARGIN, cy - WORK_AREA_SIZE[1] / 2 + CROWDED_MARGIN
    wx = (WORK_AREA_SIZE[0] - 2 * CROWDED_MARGIN) / nx
    wy = (WORK_AREA_SIZE[1] - 2 * CROWDED_MARGIN) / ny
    if len(tags) > nx * ny:
        raise ConfigError(f"at most {nx * ny} blocks fit the work area", key="blocks", value=len(tags))
    free = {(ix, iy) for ix in range(nx) for iy in range(ny)}
    placed: dict[int, tuple[float, float, float, np.ndarray]] = {}
    g = CROWDED_GAP / 2

    def fit(idxs: list[int], x0: float, x1: float, y0: float, y1: float, along_x: bool) -> None:
        for k in range(60):
            spread = 14.0 if k < 50 else 0.0
            yaw = _yaw_for(tags[idxs[0]], rng, spread)
            ux, uy = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
            if len(idxs) == 2:
                # The pair's own axis runs along the two cells; the blocks share a face across the cell edge.
                dev = yaw - 90.0 * round(yaw / 90.0)  # any quarter turn of a square shows a face
                ang = math.radians(dev) + (0.0 if along_x else math.pi / 2)
                d = (size + TOUCH_GAP) / 2
                centres = [(ux - d * math.cos(ang), uy - d * math.sin(ang)),
                           (ux + d * math.cos(ang), uy + d * math.sin(ang))]
            else:
                centres = [(ux, uy)]
            if k == 59:
                centres = [((x0 + x1) / 2 + (c[0] - ux), (y0 + y1) / 2 + (c[1] - uy)) for c in centres]
            yaws = [yaw] + ([yaw if not tags[idxs[1]] else
                             float((yaw + 90.0 * int(rng.integers(0, 4)) + 180.0) % 360.0 - 180.0)]
                            if len(idxs) == 2 else [])
            polys = [_square(px, py, math.radians(w), half) for (px, py), w in zip(centres, yaws, strict=True)]
            if all(_inside_rect(p, x0 + g, x1 - g, y0 + g, y1 - g) for p in polys) or k == 59:
                for i, (px, py), w, p in zip(idxs, centres, yaws, polys, strict=True):
                    placed[i] = (px, py, w, p)
                return

    for i, j in pairs:
        options = sorted(((ix, iy), (ix + dx, iy + dy)) for (ix, iy) in free for dx, dy in ((1, 0), (0, 1))
                         if (ix + dx, iy + dy) in free)
        if not options:
            raise ConfigError("too many touching pairs for the work area", key="touching_pairs", value=len(pairs))
        a, b = options[int(rng.integers(0, len(options)))]
        free -= {a, b}
        fit([i, j], x_lo + min(a[0], b[0]) * wx, x_lo + (max(a[0], b[0]) + 1) * wx,
            y_lo + min(a[1], b[1]) * wy, y_lo + (max(a[1], b[1]) + 1) * wy, along_x=a[1] == b[1])
    cells = sorted(free)
    order = rng.permutation(len(cells))
    singles = [i for i in range(len(tags)) if i not in partner and i not in in_pair_second]
    for i, c in zip(singles, (cells[k] for k in order), strict=False):
        fit([i], x_lo + c[0] * wx, x_lo + (c[0] + 1) * wx, y_lo + c[1] * wy, y_lo + (c[1] + 1) * wy, True)
    return placed


def _try_layout(tags: list[bool], size: float, pairs: list[tuple[int, int]], rng: np.random.Generator,
                tries: int, spread: float | None, candidates: int, gap: float, margin: float
                ) -> dict[int, tuple[float, float, float, np.ndarray]] | None:
    partner = {i: j for i, j in pairs}
    in_pair_second = {j for _, j in pairs}
    half = size / 2
    cx, cy, _ = WORK_AREA_CENTRE
    hx, hy = WORK_AREA_SIZE[0] / 2, WORK_AREA_SIZE[1] / 2
    placed: dict[int, tuple[float, float, float, np.ndarray]] = {}
    # Pairs first: they need the most room.
    order = [i for i, _ in pairs] + [i for i in range(len(tags)) if i not in partner and i not in in_pair_second]
    for i in order:
        # Of a few valid spots, the one farthest from the blocks already down: random sequential placement
        # jams long before the area is full, and keeping clear of the others leaves room for the rest.
        best: tuple[float, list, list] | None = None
        found = 0
        for _ in range(tries):
            yaw = _yaw_for(tags[i], rng, spread)
            x = float(rng.uniform(cx - hx, cx + hx))
            y = float(rng.uniform(cy - hy, cy + hy))
            units = [(i, x, y, yaw)]
            if i in partner:
                # The partner sits one edge away along the block's own x or y axis: face to face.
                ang = np.radians(yaw) + (np.pi / 2) * int(rng.integers(0, 4))
                d = size + TOUCH_GAP
                j = partner[i]
                yaw_j = yaw
                if tags[j]:
                    # A tag block's partner keeps its faces parallel but its tag turned a random quarter.
                    yaw_j = float((yaw + 90.0 * int(rng.integers(0, 4)) + 180.0) % 360.0 - 180.0)
                units.append((j, x + d * float(np.cos(ang)), y + d * float(np.sin(ang)), yaw_j))
            polys = [_square(ux, uy, np.radians(uyaw), half) for _, ux, uy, uyaw in units]
            if not all(in_work_area(p, margin) for p in polys):
                continue
            if any(_collides(p, (ux, uy), placed, size, gap) for p, (_, ux, uy, _) in zip(polys, units, strict=True)):
                continue
            clearance = min((math.hypot(ux - qx, uy - qy) for _, ux, uy, _ in units
                             for qx, qy, _, _ in placed.values()), default=0.0)
            if best is None or clearance > best[0]:
                best = (clearance, units, polys)
            found += 1
            if found >= candidates or not placed:
                break
        if best is None:
            return None
        for (idx, ux, uy, uyaw), p in zip(best[1], best[2], strict=True):
            placed[idx] = (ux, uy, uyaw, p)
    return placed
