"""The vendor's ``calibration.yaml``: per-axis corrections of mapped table coordinates.

Three sections, ``pixel`` (applied to pixel-to-table results), ``kinematics`` (applied before picking) and
``depth`` (applied to depth-camera results), each ``offset: [x, y, z]`` and ``scale: [x, y, z]``; a corrected
coordinate is ``p * scale + offset`` per axis. Other keys are kept and written back.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from armsight.config.yaml_io import number_list, read_yaml, require, write_yaml
from armsight.errors import ConfigError
from armsight.geometry.axis_correction import AxisCorrection

SECTIONS = ("pixel", "kinematics", "depth")


def default_calibration_path() -> Path:
    """Identity corrections (offset 0, scale 1): what the simulator needs."""
    return Path(str(resources.files("armsight.config").joinpath("defaults/calibration.yaml")))


@dataclass
class CalibrationConfig:
    pixel: AxisCorrection = field(default_factory=AxisCorrection)
    kinematics: AxisCorrection = field(default_factory=AxisCorrection)
    depth: AxisCorrection = field(default_factory=AxisCorrection)
    source: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_document(self) -> dict[str, Any]:
        doc: dict[str, Any] = {name: getattr(self, name).to_document() for name in SECTIONS}
        doc.update(self.extra)
        return doc


def parse_calibration(doc: dict[str, Any], source: str = "<calibration>") -> CalibrationConfig:
    sections = {}
    for name in SECTIONS:
        sec = require(doc, name, source)
        if not isinstance(sec, dict):
            raise ConfigError("expected a mapping with offset and scale", file=source, key=name, value=sec)
        offset = number_list(require(sec, "offset", source, f"{name}."), 3, source, f"{name}.offset")
        scale = number_list(require(sec, "scale", source, f"{name}."), 3, source, f"{name}.scale")
        if np.any(scale == 0):
            raise ConfigError("a scale of 0 collapses the axis", file=source, key=f"{name}.scale", value=scale.tolist())
        sections[name] = AxisCorrection(offset=offset, scale=scale)
    extra = {k: v for k, v in doc.items() if k not in SECTIONS}
    return CalibrationConfig(**sections, source=source, extra=extra)


def read_calibration(path: str | Path | None = None) -> CalibrationConfig:
    p = Path(path) if path is not None else default_calibration_path()
    return parse_calibration(read_yaml(p), str(p))


def write_calibration(path: str | Path, cfg: CalibrationConfig, header: str | None = None) -> Path:
    return write_yaml(path, cfg.to_document(), header=header)
