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

BACKGROUND = "background"
TABLE = "table"
LOW, HIGH = 0.5, 99.5  # percentiles of a colour's pixels that its box spans before widening
WIDEN = 6  # LAB units added on every side (unseen light and shades)
MAX_TAKEN = 0.002  # at most this fraction of other pixels a box may take on any one side it is pulled in from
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


def _lab_pixels(frames: Sequence[LabelledFrame], label: str, rng: np.random.Generator,
                erode: bool) -> np.ndarray:
    out = []
    kernel = np.ones((2 * ERODE_PX + 1, 2 * ERODE_PX + 1), np.uint8)
    for f in frames:
        m = f.masks.get(label)
        if m is None or not m.any():
            continue
        if erode:
            m = cv2.erode(m.astype(np.uint8), kernel).astype(bool)
        lab = cv2.cvtColor(f.image, cv2.COLOR_BGR2LAB)
        out.append(lab[m])
    if not out:
        return np.zeros((0, 3), np.uint8)
    px = np.concatenate(out)
    if len(px) > MAX_SAMPLES:
        px = px[rng.choice(len(px), MAX_SAMPLES, replace=False)]
    return px


def _inside(px: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.all((px >= lo) & (px <= hi), axis=-1)


def _box_distance(px: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    p = px.astype(float)
    d = np.maximum(np.maximum(lo - p, 0.0), np.maximum(p - hi, 0.0))
    return np.linalg.norm(d, axis=-1)


def fit_box(own: np.ndarray, others: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A box around ``own`` pixels (robust range, widened) pulled in, one side at a time, wherever it takes
    more than :data:`MAX_TAKEN` of ``others``."""
    o = own.astype(float)
    lo = np.clip(np.floor(np.percentile(o, LOW, axis=0)) - WIDEN, 0, 255)
    hi = np.clip(np.ceil(np.percentile(o, HIGH, axis=0)) + WIDEN, 0, 255)
    if len(others) == 0:
        return lo.astype(int), hi.astype(int)
    oth = others.astype(float)
    for _ in range(400):
        taken = _inside(oth, lo, hi)
        if taken.mean() <= MAX_TAKEN:
            break
        # The side whose one-unit pull frees the most other pixels per own pixel lost.
        best = None
        for ch in range(3):
            for side in (0, 1):
                nlo, nhi = lo.copy(), hi.copy()
                if side == 0:
                    nlo[ch] += 1
                else:
                    nhi[ch] -= 1
                if nlo[ch] > nhi[ch]:
                    continue
                freed = taken.sum() - _inside(oth, nlo, nhi).sum()
                lost = _inside(o, lo, hi).sum() - _inside(o, nlo, nhi).sum()
                score = freed / (lost + 1.0)
                if best is None or score > best[0]:
                    best = (score, nlo, nhi)
        if best is None or best[0] <= 0:
            break
        lo, hi = best[1], best[2]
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
    train_px = {lab: _lab_pixels(train, lab, rng, erode=lab in colours) for lab in labels}
    held_px = {lab: _lab_pixels(held, lab, rng, erode=lab in colours) for lab in labels}
    config = base
    reports = []
    for c in colours:
        others = np.concatenate([train_px[k] for k in labels if k != c] or [np.zeros((0, 3), np.uint8)])
        if len(train_px[c]) == 0:
            raise ConfigError("no training pixels for a colour", key="colours", value=c)
        lo, hi = fit_box(train_px[c], others)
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
                for name, label in label_of.items():
                    if label in masks:
                        masks[label] |= seg == name
                on_colour = np.logical_or.reduce([masks[c] for c in colour_labels])
                masks[TABLE] = seg == "table"
                # Everything else (the sheet, tag blocks, distractors, the arm) no colour may take.
                masks[BACKGROUND] = ~on_colour & ~masks[TABLE]
                frames.append(LabelledFrame(image=img, masks=masks, name=f"seed{cfg.seed}_t{t:g}"))
        finally:
            cell.close()
    return frames
