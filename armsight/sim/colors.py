"""Block colours that stay inside the vendor's default LAB thresholds under the simulator's lighting."""

from __future__ import annotations

import cv2
import numpy as np

# Vendor defaults (jetarm.md), OpenCV 8-bit LAB.
VENDOR_THRESHOLDS: dict[str, tuple[tuple[int, int, int], tuple[int, int, int]]] = {
    "red": ((9, 146, 146), (160, 187, 207)),
    "green": ((72, 49, 128), (203, 113, 197)),
    "blue": ((11, 115, 46), (172, 178, 117)),
}
# How much a lit top face's brightness can differ from its material colour across the work area, with the
# light variation on (key light 0.8-1.12, ambient 0.9-1.08): checked at both ends, with a margin.
LIGHT_FACTORS = (0.72, 1.12)
MARGIN = 5


def lab_of(rgb: tuple[float, float, float] | np.ndarray, factor: float = 1.0) -> np.ndarray:
    """8-bit OpenCV LAB of a MuJoCo rgb (0..1) rendered at this light factor."""
    bgr = np.clip(np.asarray(rgb, float)[::-1] * factor * 255.0, 0, 255).round().astype(np.uint8)
    return cv2.cvtColor(bgr.reshape(1, 1, 3), cv2.COLOR_BGR2LAB).reshape(3).astype(int)


def inside_thresholds(label: str, rgb, margin: int = MARGIN) -> bool:
    lo, hi = (np.asarray(v) for v in VENDOR_THRESHOLDS[label])
    for f in LIGHT_FACTORS:
        lab = lab_of(rgb, f)
        if np.any(lab < lo + margin) or np.any(lab > hi - margin):
            return False
    return True


def shade_within_thresholds(label: str, rgb, rng: np.random.Generator, tries: int = 200) -> tuple[float, ...]:
    """A random shade of ``rgb`` (brightness and tint jitter) whose render stays inside the thresholds."""
    base = np.asarray(rgb, float)
    for _ in range(tries):
        cand = np.clip(base * rng.uniform(0.88, 1.1) + rng.uniform(-0.035, 0.035, size=3), 0.0, 1.0)
        if inside_thresholds(label, cand):
            return tuple(float(c) for c in cand)
    return tuple(float(c) for c in base)
