"""A detected blob's image geometry: what the pixel-coordinate and object-pose apps print.

Conventions: pixel coordinates (x right, y down) with the origin at the centre of the top-left pixel
(OpenCV's). ``yaw_deg`` is the minimum-area rectangle's angle folded into [-45, 45): a cube looks the same
every 90 degrees, so any other range would invent a distinction the image does not carry. Positive yaw turns
the rectangle's edges clockwise on the screen (from +x toward +y, the image's own sense of rotation).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


def normalize_yaw_deg(angle_deg: float | np.ndarray, period: float = 90.0) -> float | np.ndarray:
    """Fold an angle into [-period/2, period/2)."""
    half = period / 2.0
    r = (np.asarray(angle_deg, dtype=float) + half) % period - half
    return float(r) if r.ndim == 0 else r


@dataclass(frozen=True)
class Blob:
    """One region: centre, size and angle of its minimum-area rectangle, its corners, area and contour."""

    center: tuple[float, float]  # (x, y) px
    size: tuple[float, float]  # (width, height) px of the min-area rectangle, as OpenCV orders them
    rect_angle_deg: float  # OpenCV's minAreaRect angle, as returned
    yaw_deg: float  # rect angle folded into [-45, 45)
    corners: np.ndarray  # (4, 2) float32, cv2.boxPoints order
    area: float  # contour area, px^2
    contour: np.ndarray  # (N, 1, 2) int32, as cv2.findContours returns it

    @property
    def rect(self) -> tuple[tuple[float, float], tuple[float, float], float]:
        """The cv2 RotatedRect tuple ((cx, cy), (w, h), angle)."""
        return self.center, self.size, self.rect_angle_deg

    @property
    def center_int(self) -> tuple[int, int]:
        return int(round(self.center[0])), int(round(self.center[1]))


def blob_from_contour(contour: np.ndarray, area: float | None = None) -> Blob:
    (cx, cy), (w, h), ang = cv2.minAreaRect(contour)
    return Blob(center=(float(cx), float(cy)), size=(float(w), float(h)), rect_angle_deg=float(ang),
                yaw_deg=normalize_yaw_deg(float(ang)), corners=cv2.boxPoints(((cx, cy), (w, h), ang)),
                area=float(cv2.contourArea(contour) if area is None else area), contour=contour)
