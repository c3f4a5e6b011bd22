"""Seeded scenario layouts: which blocks, where, at what yaw; and the options of a simulated run.

A layout is a pure function of its :class:`ScenarioConfig`: same seed, same scene, every time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armsight.errors import ConfigError

COLOR_LABELS = ("red", "green", "blue")
TAG_LABELS = ("tag1", "tag2", "tag3")
LABELS = COLOR_LABELS + TAG_LABELS
MOVING_TARGETS = LABELS + ("face",)

BLOCK_SIZE = 0.03  # edge of every cube, metres
# The white work area (jetarm.md): 0.13 m along x, 0.167 m along y, centred here on the table.
WORK_AREA_CENTRE = (0.1655, 0.009, 0.0)
WORK_AREA_SIZE = (0.13, 0.167)
# Blocks keep this far from the white area's edge and from each other (except touching pairs).
EDGE_MARGIN = 0.004
MIN_GAP = 0.004
# Touching pairs are laid this far apart so the solver starts without penetration.
TOUCH_GAP = 0.0002


def tag_id(label: str) -> int:
    """tag36h11 id carried by a tag block ("tag2" -> 2)."""
    if label not in TAG_LABELS:
        raise ConfigError("not a tag label", key="label", value=label)
    return int(label[3:])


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
    moving_target: str | None = None  # "red"/"green"/"blue"/"tag1".."tag3"/"face" on a scripted carrier
    overview_camera: bool = True

    def validate(self) -> None:
        if self.labels is None and not (0 <= self.blocks <= 12):
            raise ConfigError("blocks must be 0..12", key="blocks", value=self.blocks)
        if self.labels is not None:
            for lab in self.labels:
                if lab not in LABELS:
                    raise ConfigError(f"unknown block label; use one of {', '.join(LABELS)}", key="labels",
                                      value=lab)
        if self.touching_pairs < 0:
            raise ConfigError("touching_pairs must be >= 0", key="touching_pairs", value=self.touching_pairs)
        if self.moving_target is not None and self.moving_target not in MOVING_TARGETS:
            raise ConfigError(f"unknown moving target; use one of {', '.join(MOVING_TARGETS)}",
                              key="moving_target", value=self.moving_target)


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


_CIRCUM = BLOCK_SIZE / 2 * math.sqrt(2.0)


def _collides(poly: np.ndarray, centre: tuple[float, float],
              placed: dict[int, tuple[float, float, float, np.ndarray]]) -> bool:
    for qx, qy, _, qpoly in placed.values():
        dist = math.hypot(centre[0] - qx, centre[1] - qy)
        if dist >= 2 * _CIRCUM + MIN_GAP:
            continue  # far apart whatever the yaws
        if dist < BLOCK_SIZE + MIN_GAP or not _separated(poly, qpoly, MIN_GAP):
            return True
    return False


def _inside_work_area(poly: np.ndarray) -> bool:
    cx, cy, _ = WORK_AREA_CENTRE
    hx, hy = WORK_AREA_SIZE[0] / 2 - EDGE_MARGIN, WORK_AREA_SIZE[1] / 2 - EDGE_MARGIN
    return bool(np.all(np.abs(poly[:, 0] - cx) <= hx) and np.all(np.abs(poly[:, 1] - cy) <= hy))


def _yaw_for(label: str, rng: np.random.Generator) -> float:
    # A plain cube looks the same every 90 degrees, so its yaw is drawn (and reported) in [-45, 45); a tag
    # block's tag makes the full turn meaningful.
    return float(rng.uniform(-45.0, 45.0) if label in COLOR_LABELS else rng.uniform(-180.0, 180.0))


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
    for _ in range(k):
        lab = str(rng.choice(LABELS))
        pairs.append((len(labels), len(labels) + 1))
        labels += [lab, lab]
    rest = n - 2 * k
    first = list(rng.permutation(LABELS))[: min(rest, len(LABELS))]
    more = [str(rng.choice(LABELS)) for _ in range(rest - len(first))]
    labels += [str(x) for x in first] + more
    return labels, pairs


def layout_blocks(cfg: ScenarioConfig, restarts: int = 40, tries_per_block: int = 400) -> list[BlockPlacement]:
    """Random non-overlapping placements fully inside the white work area, seeded by ``cfg.seed``."""
    cfg.validate()
    rng = np.random.default_rng(cfg.seed)
    labels, pairs = _choose_labels(cfg, rng)
    for _ in range(restarts):
        # Greedy placement can paint itself into a corner; then start over (still from the same stream).
        placed = _try_layout(labels, pairs, rng, tries_per_block)
        if placed is not None:
            half = BLOCK_SIZE / 2
            return [BlockPlacement(name=f"block{i}_{lab}", label=lab, position=(placed[i][0], placed[i][1], half),
                                   yaw_deg=placed[i][2]) for i, lab in enumerate(labels)]
    raise ConfigError("could not lay the blocks out without overlap; use fewer blocks", key="blocks",
                      value=len(labels))


def _try_layout(labels: list[str], pairs: list[tuple[int, int]], rng: np.random.Generator,
                tries: int) -> dict[int, tuple[float, float, float, np.ndarray]] | None:
    partner = {i: j for i, j in pairs}
    in_pair_second = {j for _, j in pairs}
    half = BLOCK_SIZE / 2
    cx, cy, _ = WORK_AREA_CENTRE
    hx, hy = WORK_AREA_SIZE[0] / 2, WORK_AREA_SIZE[1] / 2
    placed: dict[int, tuple[float, float, float, np.ndarray]] = {}
    # Pairs first: they need the most room.
    order = [i for i, _ in pairs] + [i for i in range(len(labels)) if i not in partner and i not in in_pair_second]
    for i in order:
        lab = labels[i]
        for _ in range(tries):
            yaw = _yaw_for(lab, rng)
            x = float(rng.uniform(cx - hx, cx + hx))
            y = float(rng.uniform(cy - hy, cy + hy))
            units = [(i, x, y, yaw)]
            if i in partner:
                # The partner sits one edge away along the block's own x or y axis: face to face.
                ang = np.radians(yaw) + (np.pi / 2) * int(rng.integers(0, 4))
                d = BLOCK_SIZE + TOUCH_GAP
                j = partner[i]
                yaw_j = yaw
                if labels[j] not in COLOR_LABELS:
                    # A tag block's partner keeps its faces parallel but its tag turned a random quarter.
                    yaw_j = float((yaw + 90.0 * int(rng.integers(0, 4)) + 180.0) % 360.0 - 180.0)
                units.append((j, x + d * float(np.cos(ang)), y + d * float(np.sin(ang)), yaw_j))
            polys = [_square(ux, uy, np.radians(uyaw), half) for _, ux, uy, uyaw in units]
            if not all(_inside_work_area(p) for p in polys):
                continue
            if any(_collides(p, (ux, uy), placed) for p, (_, ux, uy, _) in zip(polys, units, strict=True)):
                continue
            for (idx, ux, uy, uyaw), p in zip(units, polys, strict=True):
                placed[idx] = (ux, uy, uyaw, p)
            break
        else:
            return None
    return placed
