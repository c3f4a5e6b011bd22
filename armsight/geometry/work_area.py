"""The white work area on the table (jetarm.md), in the world frame (the place positions are the catalogue's,
:mod:`armsight.config.catalogue`).

The white rectangle is 0.13 m along x by 0.167 m along y, centred at (0.1655, 0.009, 0); the calibration
tag sits at its centre. Everything that draws, lays out, crops to or scores against the work area takes
these numbers from here.
"""

from __future__ import annotations

import numpy as np

WORK_AREA_CENTRE = (0.1655, 0.009, 0.0)
WORK_AREA_SIZE = (0.13, 0.167)  # along x, along y
WORK_AREA_HALF_SIZE = (WORK_AREA_SIZE[0] / 2, WORK_AREA_SIZE[1] / 2)
WORK_AREA_BORDER = 0.012  # width of the black border around the white rectangle (as the simulator draws it)


def work_area_corners(centre: tuple[float, float, float] = WORK_AREA_CENTRE,
                      size: tuple[float, float] = WORK_AREA_SIZE) -> np.ndarray:
    """(4, 3) world corners of the work area, counter-clockwise seen from above."""
    cx, cy, cz = centre
    hx, hy = size[0] / 2.0, size[1] / 2.0
    return np.array([[cx - hx, cy - hy, cz], [cx + hx, cy - hy, cz], [cx + hx, cy + hy, cz],
                     [cx - hx, cy + hy, cz]])


def point_in_work_area(x: float, y: float, margin: float = 0.0) -> bool:
    """:func:`in_work_area` for one point as two floats (no arrays: cheap enough for every object of every
    frame)."""
    cx, cy, _ = WORK_AREA_CENTRE
    return abs(x - cx) <= WORK_AREA_HALF_SIZE[0] - margin and abs(y - cy) <= WORK_AREA_HALF_SIZE[1] - margin


def in_work_area(xy: np.ndarray | tuple[float, float], margin: float = 0.0) -> bool:
    """Whether every point of ``xy`` ((2,) or (N, 2), world x y) lies at least ``margin`` inside the white area
    (a negative margin allows that far outside)."""
    p = np.atleast_2d(np.asarray(xy, dtype=float))
    cx, cy, _ = WORK_AREA_CENTRE
    hx, hy = WORK_AREA_HALF_SIZE[0] - margin, WORK_AREA_HALF_SIZE[1] - margin
    return bool(np.all(np.abs(p[:, 0] - cx) <= hx) and np.all(np.abs(p[:, 1] - cy) <= hy))
