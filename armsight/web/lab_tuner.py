"""The dashboard's LAB threshold tuner: the run's ``lab_config.yaml`` as JSON, a proposed range from sampled
pixels, a mask for a range, and saving (the vendor's format, other keys kept, the old file kept as ``.bak``).

What the file cannot hold is refused before anything is written: a colour name that is no ROS parameter name,
a bound that is not three whole numbers in 0..255, a min above its max, a field that is none of ``min``/``max``.
A save is read back through armsight's own reader before it replaces the file, so what is written is what the
next run reads.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from armsight.config.lab_config import (
    PARAMS_KEY,
    RANGES_KEY,
    ROOT_KEY,
    LabConfig,
    dump_lab_config,
    load_lab_config,
    parse_lab_config,
)
from armsight.errors import ConfigError
from armsight.vision.color_detect import blur_to_lab, color_mask

NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")  # what a ROS 2 parameter name segment may be
SAMPLE_MIN_PIXELS = 4


def as_json(cfg: LabConfig, path: Path | None) -> dict[str, Any]:
    return {"path": None if path is None else str(path), "source": cfg.source,
            "colors": {n: {"min": list(r.lower), "max": list(r.upper)} for n, r in cfg.ranges.items()}}


def updated(cfg: LabConfig, body: Any, source: str | None = None) -> LabConfig:
    """``cfg`` with the colours of ``body`` (``{"colors": {name: {"min": [L, a, b], "max": [L, a, b]}}}``)
    added or replaced, checked as the file's reader checks it (ConfigError names the colour and the field)."""
    if not isinstance(body, dict) or set(body) - {"colors"} or not isinstance(body.get("colors"), dict):
        raise ConfigError('expected {"colors": {NAME: {"min": [L, a, b], "max": [L, a, b]}}}', key="body",
                          value=sorted(body) if isinstance(body, dict) else type(body).__name__)
    doc = cfg.to_document()
    ranges = doc[ROOT_KEY][PARAMS_KEY][RANGES_KEY]
    for name, entry in body["colors"].items():
        if not isinstance(name, str) or not NAME.match(name):
            raise ConfigError("a colour's name must be a ROS parameter name (a letter, then letters, digits or _)",
                              key="colors", value=name)
        if not isinstance(entry, dict) or set(entry) != {"min", "max"}:
            raise ConfigError("expected exactly 'min' and 'max'", key=f"colors.{name}",
                              value=sorted(entry) if isinstance(entry, dict) else entry)
        ranges[name] = {"min": entry["min"], "max": entry["max"]}
    return parse_lab_config(doc, source or cfg.source or "<dashboard>")


def save(cfg: LabConfig, path: Path) -> LabConfig:
    """Write ``cfg`` to ``path`` (the old file kept as ``path.bak``); the file as armsight reads it back."""
    path = Path(path)
    text = dump_lab_config(cfg)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp.write_text(text)
        back = load_lab_config(tmp)  # a file the reader refuses never replaces a good one
        if {n: (r.lower, r.upper) for n, r in back.ranges.items()} != \
                {n: (r.lower, r.upper) for n, r in cfg.ranges.items()}:
            raise ConfigError("the written file does not read back as saved", file=str(path))
        if path.exists():
            shutil.copy2(path, path.with_name(path.name + ".bak"))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return load_lab_config(path)


def _box(box: Any, shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    if not isinstance(box, list | tuple) or len(box) != 4 or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) for v in box):
        raise ConfigError("expected [x, y, w, h] in image pixels", key="box", value=box)
    x, y, w, h = (int(round(v)) for v in box)
    H, W = shape[:2]
    x0, y0, x1, y1 = max(0, x), max(0, y), min(W, x + max(w, 1)), min(H, y + max(h, 1))
    if x1 - x0 < 1 or y1 - y0 < 1:
        raise ConfigError(f"the box lies outside the {W}x{H} image", key="box", value=box)
    return x0, y0, x1 - x0, y1 - y0


def propose(bgr: np.ndarray, box: Any) -> dict[str, Any]:
    """A LAB range around the pixels of ``box`` (x, y, w, h) of a frame: their robust spread, widened as
    ``armsight calibrate colors`` widens a learned colour (the same LAB as the detector's: blurred, 8-bit)."""
    from armsight.calibration.colors import fit_box

    x, y, w, h = _box(box, bgr.shape)
    lab = blur_to_lab(bgr)[y:y + h, x:x + w].reshape(-1, 3)
    if len(lab) < SAMPLE_MIN_PIXELS:
        raise ConfigError(f"sample at least {SAMPLE_MIN_PIXELS} pixels", key="box", value=list(box))
    lo, hi = fit_box(lab, np.zeros((0, 3)))
    return {"min": [int(v) for v in lo], "max": [int(v) for v in hi], "pixels": int(len(lab)),
            "box": [x, y, w, h]}


def mask(bgr: np.ndarray, lo: Any, hi: Any) -> np.ndarray:
    """The detector's mask (mono8, 255 inside) of a frame for the range ``lo``..``hi``."""
    from armsight.config.lab_config import LabRange

    def bound(v: Any, which: str) -> tuple[int, int, int]:
        if not isinstance(v, list | tuple) or len(v) != 3 or not all(
                isinstance(x, int) and not isinstance(x, bool) for x in v):
            raise ConfigError("expected three integers [L, a, b]", key=which, value=v)
        return int(v[0]), int(v[1]), int(v[2])

    return color_mask(blur_to_lab(bgr), LabRange("mask", bound(lo, "min"), bound(hi, "max")))


def save_path(read_from: Path | None, config_dir: Path | None) -> Path:
    """Where the tuner saves: the file the run read; when it read the shipped defaults, ``--config-dir``'s
    ``lab_config.yaml``, else ``lab_config.yaml`` in the current folder (never the package's own file)."""
    if read_from is not None:
        return Path(read_from)
    return (Path(config_dir) if config_dir is not None else Path(".")) / "lab_config.yaml"
