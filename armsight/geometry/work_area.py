"""The white work area on the table (jetarm.md): 0.13 m along x by 0.167 m along y, centred at
(0.1655, 0.009, 0) in the world frame. The calibration tag sits at its centre."""

from __future__ import annotations

WORK_AREA_CENTRE = (0.1655, 0.009, 0.0)
WORK_AREA_SIZE = (0.13, 0.167)
