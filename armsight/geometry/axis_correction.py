"""A per-axis correction of table points, ``p * scale + offset`` on each of x, y and z: what the vendor's
calibration.yaml holds (:mod:`armsight.config.calibration_file`) and the vendor's table mapping applies."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True, eq=False)
class AxisCorrection:
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    scale: np.ndarray = field(default_factory=lambda: np.ones(3))

    def __post_init__(self) -> None:
        object.__setattr__(self, "offset", np.asarray(self.offset, dtype=float).reshape(3))
        object.__setattr__(self, "scale", np.asarray(self.scale, dtype=float).reshape(3))

    def apply(self, p: np.ndarray) -> np.ndarray:
        """p * scale + offset, on (3,) or (N, 3)."""
        return np.asarray(p, dtype=float) * self.scale + self.offset

    def invert(self, p: np.ndarray) -> np.ndarray:
        return (np.asarray(p, dtype=float) - self.offset) / self.scale

    @property
    def is_identity(self) -> bool:
        return bool(np.all(self.offset == 0) and np.all(self.scale == 1))

    def to_document(self) -> dict[str, Any]:
        return {"offset": self.offset.tolist(), "scale": self.scale.tolist()}
