"""Colour thresholds learned from labelled frames: ``armsight calibrate colors``.

A labelled frame is a BGR image and, per label, a mask of its pixels: a colour's label ("red", "green", ...)
marks that colour's blocks, anything else ("table", "background", ...) marks pixels no colour may take. In the
simulator the masks come from the segmentation (every pixel off a colour block is background; the table's own
pixels are known too); on a real arm from rectangles and polygons a person marks on saved frames
(:func:`load_marked_frames`).

Each colour's box (8-bit OpenCV LAB, the vendor's ``lab_config.yaml`` format) spans the robust range of its
training pixels, widened by a margin, then pulled in on any side where it would take more than a sliver of
background or of another colour's pixels. Reported per colour: the margin (LAB units) from its box to the
nearest other colour's pixels and to the table's (a low percentile of the point-to-box distance, so a few
stray pixels do not decide it), and on held-out frames the fraction of its pixels the box misses and of the
others' it takes.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from armsight.config.lab_config import LabConfig, LabRange
from armsight.errors import ConfigError
from armsight.vision.color_detect import blur_to_lab

BACKGROUND = "background"
TABLE = "table"
LOW, HIGH = 0.5, 99.5  # with no others to keep out: the percentiles a box spans before widening
WIDEN = 6  # LAB units added on every side then (unseen light and shades)
CORE = (25.0, 75.0)  # percentiles of a colour's pixels the box grows from
GROW_STEPS = (1, 2, 4, 8, 16)  # LAB units a side may move in one step of the growth
GROW_EPS = 1e-6  # others' fraction a unit of growth costs beside what it takes (so equal gains go the short way)
MAX_TAKEN = 0.002  # at most this fraction of other pixels a box may take (summed over the other labels)
BLOCK_FULL = 0.85  # a block with this fraction of its pixels inside counts as kept whole
PIXEL_WEIGHT = 0.05  # a block's value per fraction of its pixels, beside that
MARGIN_PERCENTILE = 1.0
ERODE_PX = 2  # block masks lose their edge pixels (blended with what is behind)
MAX_SAMPLES = 60000  # per label, pixels kept for fitting (a seeded subsample)


@dataclass
class LabelledFrame:
    image: np.ndarray  # BGR uint8
    masks: dict[str, np.ndarray]  # label -> bool mask (H, W)
    name: str = ""


@dataclass
class ColourReport:
    name: str
    lower: tuple[int, int, int]
    upper: tuple[int, int, int]
    nearest_colour: str | None
    margin_to_nearest_colour: float | None  # LAB units
    margin_to_table: float | None
    heldout_missed: float | None  # fraction of this colour's held-out pixels outside its box
    heldout_taken: float | None  # fraction of other held-out pixels (other colours, background) inside its box
    train_pixels: int = 0


@dataclass
class ColourCalibration:
    config: LabConfig
    colours: list[ColourReport]
    train_frames: int
    heldout_frames: int
    extra: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"train_frames": self.train_frames, "heldout_frames": self.heldout_frames, **self.extra,
                "colours": {c.name: {k: v for k, v in c.__dict__.items() if k != "name"} for c in self.colours}}


def _lab_pixels(frames: Sequence[LabelledFrame], label: str, rng: np.random.Generator, erode: bool,
                blocks: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """The label's pixels in LAB as the detector sees them (after its blur), a seeded subsample; with
    ``blocks`` also each pixel's block (a connected piece of the eroded mask, numbered over all frames)."""
    out, ids = [], []
    kernel = np.ones((2 * ERODE_PX + 1, 2 * ERODE_PX + 1), np.uint8)
    n_blocks = 0
    for f in frames:
        m = f.masks.get(label)
        if m is None or not m.any():
            continue
        if erode:
            m = cv2.erode(m.astype(np.uint8), kernel).astype(bool)
        lab = blur_to_lab(f.image)
        out.append(lab[m])
        if blocks:
            n, cc = cv2.connectedComponents(m.astype(np.uint8))
            ids.append(cc[m] - 1 + n_blocks)
            n_blocks += n - 1
    if not out:
        empty = np.zeros((0, 3), np.uint8)
        return (empty, np.zeros(0, int)) if blocks else empty
    px = np.concatenate(out)
    bid = np.concatenate(ids) if blocks else None
    if len(px) > MAX_SAMPLES:
        keep = rng.choice(len(px), MAX_SAMPLES, replace=False)
        px = px[keep]
        bid = bid[keep] if bid is not None else None
    return (px, bid) if blocks else px


def _inside(px: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.all((px >= lo) & (px <= hi), axis=-1)


def _box_distance(px: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    p = px.astype(float)
    d = np.maximum(np.maximum(lo - p, 0.0), np.maximum(p - hi, 0.0))
    return np.linalg.norm(d, axis=-1)


def _block_value(inside: np.ndarray, size: np.ndarray) -> float:
    """What a box is worth to the blocks it covers: a block counts in full once :data:`BLOCK_FULL` of its
    pixels are inside (the detector's opening and top-face fit cope with a ragged edge), less below that, and a
    little more for every pixel (so that, blocks being equal, the box keeps the most pixels)."""
    f = inside / np.maximum(size, 1)
    return float(np.sum(np.minimum(1.0, f / BLOCK_FULL)) + PIXEL_WEIGHT * np.sum(f))


def fit_box(own: np.ndarray, others: np.ndarray, own_blocks: np.ndarray | None = None,
            other_groups: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A box around ``own`` pixels that takes at most :data:`MAX_TAKEN` of ``others`` and keeps as many of the
    colour's blocks as that allows, then as wide a margin as the others leave.

    ``own_blocks``: each own pixel's block (default: one block); ``other_groups``: each other pixel's group (a
    label: the table, the background, another colour; default one group), each group's taken fraction counted
    on its own so that a small group (another colour) weighs as much as the table. With no others at all (a
    sample alone, as the web tuner proposes), the robust :data:`LOW`-:data:`HIGH` range widened by :data:`WIDEN`.

    1. From the core of the own pixels (the :data:`CORE` percentiles), grow: each step moves the side (by 1 to
       16 units, so a thin gap is stepped over) that adds the most block value (:func:`_block_value`) per
       fraction of others taken, as long as the others' fractions sum to at most :data:`MAX_TAKEN`. Growing,
       not pulling in from a wide box: a side is only given up where the others really are, so a bright shade
       is not lost to a patch of warm-lit white a little way beyond it.
    2. Each side then moves out into the empty room beyond it, half way to the first other pixel (the
       widest margin on both sides: shades and light not seen in training fall in, the others' stay out).
    """
    o = np.asarray(own).astype(np.int16)
    if len(others) == 0:  # nothing to keep out (a sample alone): the robust range, widened
        lo = np.clip(np.floor(np.percentile(o, LOW, axis=0)) - WIDEN, 0, 255)
        hi = np.clip(np.ceil(np.percentile(o, HIGH, axis=0)) + WIDEN, 0, 255)
        return lo.astype(int), hi.astype(int)
    bid = np.zeros(len(o), int) if own_blocks is None else np.asarray(own_blocks, int)
    size = np.bincount(bid, minlength=int(bid.max()) + 1 if len(bid) else 1).astype(float)
    lo = np.floor(np.percentile(o, CORE[0], axis=0)).astype(np.int16)
    hi = np.ceil(np.percentile(o, CORE[1], axis=0)).astype(np.int16)
    oth = np.asarray(others).astype(np.int16).reshape(-1, 3)
    grp = np.zeros(len(oth), int) if other_groups is None else np.asarray(other_groups, int)
    gsize = np.bincount(grp).astype(float) if len(grp) else np.zeros(1)
    w_oth = 1.0 / np.maximum(gsize[grp], 1.0)  # a pixel's share of its group's fraction

    counts = np.bincount(bid[_inside(o, lo, hi)], minlength=len(size)).astype(float)
    taken = float(w_oth[_inside(oth, lo, hi)].sum())
    while True:
        value = _block_value(counts, size)
        best = None
        for ch in range(3):
            rest = [c for c in range(3) if c != ch]
            own_beside = np.all([(o[:, c] >= lo[c]) & (o[:, c] <= hi[c]) for c in rest], axis=0)
            oth_beside = np.all([(oth[:, c] >= lo[c]) & (oth[:, c] <= hi[c]) for c in rest], axis=0)
            for side in (0, 1):
                edge = int(lo[ch] if side == 0 else hi[ch])
                for k in GROW_STEPS:
                    new = edge - k if side == 0 else edge + k
                    if not 0 <= new <= 255:
                        break
                    a, z = (new, edge - 1) if side == 0 else (edge + 1, new)
                    add_own = own_beside & (o[:, ch] >= a) & (o[:, ch] <= z)
                    add_oth = float(w_oth[oth_beside & (oth[:, ch] >= a) & (oth[:, ch] <= z)].sum())
                    if taken + add_oth > MAX_TAKEN:
                        break
                    c = counts + np.bincount(bid[add_own], minlength=len(size))
                    gain = _block_value(c, size) - value
                    if gain <= 0:
                        continue
                    score = gain / (add_oth + GROW_EPS * k)
                    if best is None or score > best[0]:
                        best = (score, ch, side, new, c, add_oth)
        if best is None:
            break
        _, ch, side, new, counts, add = best
        if side == 0:
            lo[ch] = new
        else:
            hi[ch] = new
        taken += add
    # 2. Out into the empty room, half way to the first other pixel (or to the end of the channel).
    for ch in range(3):
        others_ch = [c for c in range(3) if c != ch]
        beside = np.all([(oth[:, c] >= lo[c]) & (oth[:, c] <= hi[c]) for c in others_ch], axis=0)
        own_beside = np.all([(o[:, c] >= lo[c]) & (o[:, c] <= hi[c]) for c in others_ch], axis=0)
        v = oth[beside, ch]
        ov = o[own_beside, ch]
        below = v[v < lo[ch]]
        above = v[v > hi[ch]]
        # The bound may go as far as the first other pixel (none: the end of the channel), and goes half way
        # there from the own pixels' extreme.
        own_lo = min(int(lo[ch]), int(ov.min())) if len(ov) else int(lo[ch])
        own_hi = max(int(hi[ch]), int(ov.max())) if len(ov) else int(hi[ch])
        if len(below):
            first = int(below.max())
            lo[ch] = min(int(lo[ch]), max(first + 1, -((-(first + own_lo)) // 2)))
        else:
            lo[ch] = 0
        if len(above):
            first = int(above.min())
            hi[ch] = max(int(hi[ch]), min(first - 1, (first + own_hi) // 2))
        else:
            hi[ch] = 255
    return lo.astype(int), hi.astype(int)


def _margin(px: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float | None:
    if len(px) == 0:
        return None
    return round(float(np.percentile(_box_distance(px, lo, hi), MARGIN_PERCENTILE)), 2)


def learn_thresholds(frames: Sequence[LabelledFrame], colours: Sequence[str], base: LabConfig,
                     heldout_every: int = 4, seed: int = 0) -> ColourCalibration:
    """Thresholds for ``colours`` from ``frames`` (every ``heldout_every``-th frame held out for scoring);
    ``base`` gives the file's other colours and keys, kept as they are."""
    if not frames:
        raise ConfigError("no labelled frames to learn colours from", key="frames", value=0)
    held = [f for i, f in enumerate(frames) if heldout_every > 0 and i % heldout_every == heldout_every - 1]
    train = [f for f in frames if all(f is not h for h in held)] or list(frames)
    rng = np.random.default_rng(seed)
    labels = sorted({k for f in frames for k in f.masks})
    missing = [c for c in colours if c not in labels]
    if missing:
        raise ConfigError("no labelled pixels for these colours", key="colours", value=missing)
    train_px, train_blocks = {}, {}
    for lab in labels:
        if lab in colours:
            train_px[lab], train_blocks[lab] = _lab_pixels(train, lab, rng, erode=True, blocks=True)
        else:
            train_px[lab] = _lab_pixels(train, lab, rng, erode=False)
    held_px = {lab: _lab_pixels(held, lab, rng, erode=lab in colours) for lab in labels}
    config = base
    reports = []
    for c in colours:
        rest = [k for k in labels if k != c]
        others = np.concatenate([train_px[k] for k in rest] or [np.zeros((0, 3), np.uint8)])
        groups = np.concatenate([np.full(len(train_px[k]), i) for i, k in enumerate(rest)] or [np.zeros(0, int)])
        if len(train_px[c]) == 0:
            raise ConfigError("no training pixels for a colour", key="colours", value=c)
        lo, hi = fit_box(train_px[c], others, train_blocks[c], groups)
        config = config.with_range(LabRange(c, tuple(int(v) for v in lo), tuple(int(v) for v in hi)))
        neighbours = {k: _margin(train_px[k], lo, hi) for k in colours if k != c}
        neighbours = {k: v for k, v in neighbours.items() if v is not None}
        nearest = min(neighbours, key=neighbours.get) if neighbours else None
        missed = taken = None
        if held and len(held_px[c]):
            missed = round(float(1.0 - _inside(held_px[c], lo, hi).mean()), 5)
            held_others = np.concatenate([held_px[k] for k in labels if k != c] or [np.zeros((0, 3), np.uint8)])
            taken = round(float(_inside(held_others, lo, hi).mean()), 5) if len(held_others) else None
        reports.append(ColourReport(name=c, lower=tuple(int(v) for v in lo), upper=tuple(int(v) for v in hi),
                                    nearest_colour=nearest,
                                    margin_to_nearest_colour=neighbours.get(nearest) if nearest else None,
                                    margin_to_table=_margin(train_px.get(TABLE, np.zeros((0, 3))), lo, hi),
                                    heldout_missed=missed, heldout_taken=taken, train_pixels=len(train_px[c])))
    return ColourCalibration(config=config, colours=reports, train_frames=len(train), heldout_frames=len(held))


def score_config(frames: Sequence[LabelledFrame], config: LabConfig, colours: Sequence[str]) -> dict[str, Any]:
    """Per colour, the fraction of its pixels ``config`` misses and of the others' it takes (for comparing the
    learned thresholds with the vendor's on the same frames)."""
    rng = np.random.default_rng(1)
    labels = sorted({k for f in frames for k in f.masks})
    px = {lab: _lab_pixels(frames, lab, rng, erode=lab in colours) for lab in labels}
    out = {}
    for c in colours:
        r = config.get(c)
        lo, hi = np.array(r.lower), np.array(r.upper)
        others = np.concatenate([px[k] for k in labels if k != c] or [np.zeros((0, 3), np.uint8)])
        out[c] = {"missed": round(float(1 - _inside(px[c], lo, hi).mean()), 5) if len(px.get(c, [])) else None,
                  "taken": round(float(_inside(others, lo, hi).mean()), 5) if len(others) else None}
    return out


# ---- frames a person marked ------------------------------------------------------------------------------

def _region_mask(region: Any, shape: tuple[int, int], where: str) -> np.ndarray:
    mask = np.zeros(shape, np.uint8)
    if not isinstance(region, dict):
        raise ConfigError("a region is a mapping with 'label' and 'rect' or 'polygon'", file=where, value=region)
    if "rect" in region:
        r = region["rect"]
        if not (isinstance(r, list) and len(r) == 4 and all(isinstance(v, int | float) for v in r)) or r[2] <= 0 \
                or r[3] <= 0:
            raise ConfigError("rect is [x, y, width, height] in pixels", file=where, key="rect", value=r)
        x, y, w, h = (int(round(v)) for v in r)
        mask[max(0, y):y + h, max(0, x):x + w] = 1
    elif "polygon" in region:
        p = region["polygon"]
        try:
            pts = np.array(p, dtype=float).reshape(-1, 2)
        except (TypeError, ValueError):
            raise ConfigError("polygon is [[x, y], ...] in pixels", file=where, key="polygon", value=p) from None
        if len(pts) < 3:
            raise ConfigError("a polygon needs at least 3 points", file=where, key="polygon", value=p)
        cv2.fillPoly(mask, [np.round(pts).astype(np.int32)], 1)
    else:
        raise ConfigError("a region needs 'rect' or 'polygon'", file=where, key="region", value=region)
    return mask.astype(bool)


def load_marked_frames(folder: str | Path, labels_file: str | Path | None = None) -> list[LabelledFrame]:
    """Saved frames (PNGs in ``folder``) and the regions a person marked on them: a JSON or YAML file
    (default ``folder/labels.yaml`` or ``labels.json``) of the form
    ``{frames: {NAME.png: [{label: red, rect: [x, y, w, h]}, {label: table, polygon: [[x, y], ...]}]}}``.
    Only marked pixels count; unmarked ones are neither a colour nor background."""
    from armsight.config.yaml_io import read_yaml

    folder = Path(folder)
    if labels_file is None:
        for cand in ("labels.yaml", "labels.yml", "labels.json"):
            if (folder / cand).exists():
                labels_file = folder / cand
                break
        else:
            raise ConfigError("no labels.yaml or labels.json beside the frames; give --labels", file=str(folder))
    path = Path(labels_file)
    doc = json.loads(path.read_text()) if path.suffix == ".json" else read_yaml(path)
    entries = doc.get("frames") if isinstance(doc, dict) else None
    if not isinstance(entries, dict) or not entries:
        raise ConfigError("expected a mapping 'frames: {NAME.png: [regions]}'", file=str(path), key="frames")
    frames = []
    for name, regions in entries.items():
        img = cv2.imread(str(folder / name), cv2.IMREAD_COLOR)
        if img is None:
            raise ConfigError("cannot read this frame", file=str(folder / name), key=f"frames.{name}")
        if not isinstance(regions, list):
            raise ConfigError("expected a list of regions", file=str(path), key=f"frames.{name}", value=regions)
        masks: dict[str, np.ndarray] = {}
        for region in regions:
            m = _region_mask(region, img.shape[:2], f"{path}:frames.{name}")
            label = str(region.get("label", ""))
            if not label:
                raise ConfigError("a region needs a label", file=str(path), key=f"frames.{name}", value=region)
            masks[label] = masks[label] | m if label in masks else m
        frames.append(LabelledFrame(image=img, masks=masks, name=str(name)))
    return frames


# ---- labelled renders from the simulator ------------------------------------------------------------------

SIM_SEED_BASE = 9000  # not the seeds bench vision (4000+) or eval localization (7000+) score on
SIM_TIMES_S = (0.0, 4.0)  # frames per scene: the moving shadow has moved between them


def top_faces(truth: Any, shape: tuple[int, int]) -> dict[str, np.ndarray]:
    """Per block (by name), the pixels its top face projects to through the true camera (occlusion not
    applied: AND with the block's segmentation)."""
    from armsight.geometry.camera_model import CameraModel
    from armsight.geometry.table_mapping import world_to_pixel

    D = truth.D if truth.D is not None else np.zeros(5)
    camera = CameraModel(truth.K, D, shape[1], shape[0])
    out = {}
    for b in truth.blocks:
        h = b.size / 2
        a = np.radians(b.yaw_deg)
        R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        xy = np.array([[-h, -h], [h, -h], [h, h], [-h, h]]) @ R.T + np.asarray(b.position[:2])
        corners = np.column_stack([xy, np.full(4, b.position[2] + h)])
        px = world_to_pixel(corners, camera, truth.T_world_cam)
        mask = np.zeros(shape, np.uint8)
        if np.all(np.isfinite(px)):
            cv2.fillPoly(mask, [np.round(px).astype(np.int32)], 1)
        out[b.name] = mask.astype(bool)
    return out


ROI_MARGIN_PX = 24  # the detector's region (8 px round the work area) and room for a camera a little off


def work_area_region(truth: Any, shape: tuple[int, int], block_height: float,
                     margin_px: int = ROI_MARGIN_PX) -> np.ndarray:
    """The pixels of the detector's work-area region (:func:`armsight.vision.roi.work_area_roi`) seen by the
    true camera, as a mask."""
    from armsight.geometry.camera_model import CameraModel
    from armsight.geometry.table_mapping import TableMapping
    from armsight.vision.roi import work_area_roi

    D = truth.D if truth.D is not None else np.zeros(5)
    roi = work_area_roi(TableMapping(CameraModel(truth.K, D, shape[1], shape[0]), truth.T_world_cam),
                        block_height=block_height, margin_px=margin_px)
    mask = np.zeros(shape, bool)
    mask[roi.y:roi.y + roi.h, roi.x:roi.x + roi.w] = True
    return mask


def simulated_frames(profile: Any, realism: str, scenes: int = 12, seed_base: int = SIM_SEED_BASE,
                     blocks: int = 8) -> list[LabelledFrame]:
    """Labelled wrist frames at the observation pose from ``scenes`` seeded layouts at this realism level
    (light and shade variation and sensor noise on): each colour's blocks by the segmentation, the table's
    pixels, everything else background."""
    from armsight.bringup.sim_world import open_workcell
    from armsight.sim.scenario import ScenarioConfig

    frames = []
    k = 0
    while len(frames) < scenes * len(SIM_TIMES_S):
        cfg = ScenarioConfig(seed=seed_base + k, blocks=blocks, light_variation=True, shade_variation=True,
                             sensor_noise=True, overview_camera=False, realism=realism)
        k += 1
        if k > 4 * scenes + 20:
            break
        try:
            cell = open_workcell(cfg, profile)
        except ConfigError:  # a layout that does not fit: the next seed
            continue
        try:
            label_of = {p.name: p.label for p in cell.placements}
            colour_labels = cfg.cat.color_labels
            last = 0.0
            for t in SIM_TIMES_S:
                cell.advance(t - last)
                last = t
                img = cell.render_wrist()
                seg = cell.render_segmentation(geoms=True)
                masks = {c: np.zeros(seg.shape, bool) for c in colour_labels}
                on_colour = np.zeros(seg.shape, bool)
                tops = top_faces(cell.ground_truth(), seg.shape)
                for name, label in label_of.items():
                    if label in masks:
                        # A colour's pixels are its blocks' top faces: the sides are darker and the detector
                        # finds a block by its top; they are neither the colour nor background.
                        block = seg == name
                        on_colour |= block
                        masks[label] |= block & tops.get(name, False)
                masks[TABLE] = seg == "table"
                # Everything else (the sheet, tag blocks, distractors, the arm) no colour may take.
                masks[BACKGROUND] = ~on_colour & ~masks[TABLE]
                # Only what the detector looks at counts: the work area's region of the image (a little wider,
                # for an arm whose camera the calibration places a few pixels off).
                region = work_area_region(cell.ground_truth(), seg.shape, cfg.cat.block_size)
                masks = {k: m & region for k, m in masks.items()}
                frames.append(LabelledFrame(image=img, masks=masks, name=f"seed{cfg.seed}_t{t:g}"))
        finally:
            cell.close()
    return frames
