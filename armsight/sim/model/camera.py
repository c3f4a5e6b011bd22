"""The simulated wrist camera's image size and intrinsics, and how MJCF states them."""

from __future__ import annotations

import math

import numpy as np

WIDTH, HEIGHT = 640, 480
FX = FY = 450.0
CX, CY = 320.0, 240.0
FOVY_DEG = math.degrees(2.0 * math.atan((HEIGHT / 2) / FY))
# MuJoCo puts the optical axis on the sensor's centre, which in OpenCV's pixel-centre coordinates is
# (w/2 - 0.5, h/2 - 0.5); this principal offset moves it to (w/2, h/2), so K is exactly FX, FY, CX, CY.
PRINCIPAL_OFFSET_PX = (-0.5, -0.5)


def intrinsics_attrs(width: int, height: int, K: np.ndarray | None = None) -> str:
    """A camera element's intrinsics attributes for a width x height render: focal lengths and principal point
    of ``K`` (default the nominal one, optical axis at OpenCV pixel (w/2, h/2))."""
    pixel = 3e-6  # any sensor pitch will do; only the ratios matter
    if K is None:
        fx, fy, ox, oy = FX, FY, *PRINCIPAL_OFFSET_PX
    else:
        fx, fy = float(K[0, 0]), float(K[1, 1])
        # MuJoCo's principal offset moves the optical axis the other way from OpenCV's principal point.
        ox = PRINCIPAL_OFFSET_PX[0] - (float(K[0, 2]) - width / 2)
        oy = PRINCIPAL_OFFSET_PX[1] - (float(K[1, 2]) - height / 2)
    return (f'resolution="{width} {height}" sensorsize="{width * pixel:.9g} {height * pixel:.9g}" '
            f'focalpixel="{fx:.9g} {fy:.9g}" principalpixel="{ox} {oy}"')


def camera_matrix() -> np.ndarray:
    """The wrist camera's K (3x3)."""
    return np.array([[FX, 0.0, CX], [0.0, FY, CY], [0.0, 0.0, 1.0]])
