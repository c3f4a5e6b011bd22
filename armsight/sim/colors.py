"""Block colours that stay inside their LAB thresholds (the run's lab_config.yaml) under the simulator's lighting."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

# How much a lit top face's brightness can differ from its material colour across the work area, with the
# light variation on (key light 0.8-1.12, ambient 0.9-1.08): checked at both ends, with a margin.
LIGHT_FACTORS = (0.72, 1.12)
MARGIN = 5


def lab_of(rgb: tuple[float, float, float] | np.ndarray, factor: float = 1.0) -> np.ndarray:
    """8-bit OpenCV LAB of a MuJoCo rgb (0..1) rendered at this light factor."""
    bgr = np.clip(np.asarray(rgb, float)[::-1] * factor * 255.0, 0, 255).round().astype(np.uint8)
    return cv2.cvtColor(bgr.reshape(1, 1, 3), cv2.COLOR_BGR2LAB).reshape(3).astype(int)


def inside_thresholds(lab_range: Any, rgb, margin: int = MARGIN) -> bool:
    """Whether ``rgb`` renders inside ``lab_range`` (a LabRange) at both ends of the light variation."""
    lo, hi = np.asarray(lab_range.lower), np.asarray(lab_range.upper)
    for f in LIGHT_FACTORS:
        lab = lab_of(rgb, f)
        if np.any(lab < lo + margin) or np.any(lab > hi - margin):
            return False
    return True


def shade_within_thresholds(lab_range: Any, rgb, rng: np.random.Generator, tries: int = 200) -> tuple[float, ...]:
    """A random shade of ``rgb`` (brightness and tint jitter) whose render stays inside ``lab_range``."""
    base = np.asarray(rgb, float)
    for _ in range(tries):
        cand = np.clip(base * rng.uniform(0.88, 1.1) + rng.uniform(-0.035, 0.035, size=3), 0.0, 1.0)
        if inside_thresholds(lab_range, cand):
            return tuple(float(c) for c in cand)
    return tuple(float(c) for c in base)


def real_shade(rgb, rng: np.random.Generator, spread: float) -> tuple[float, ...]:
    """A random shade of ``rgb`` as real blocks of one colour vary (dye, plastic, wear): brightness within
    +-``spread`` and each channel's tint within +-``spread`` / 2, not held inside any thresholds."""
    base = np.asarray(rgb, float)
    cand = np.clip(base * rng.uniform(1 - spread, 1 + spread) + rng.uniform(-spread / 2, spread / 2, size=3), 0, 1)
    return tuple(float(c) for c in cand)
