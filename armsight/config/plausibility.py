"""Configs that parse but cannot describe this arm: a calibration tag 22 m from the camera, a 5 m correction,
a colour range no camera pixel can fall into. Each check returns the warnings as sentences (empty: plausible);
the caller decides where they go. They are warnings, not errors: a user in the middle of calibrating may
run with half-finished files on purpose.

The bounds are generous on purpose (a warning that fires on a good file teaches people to ignore it):

- the wrist camera looks at the tag from the observation pose, about 0.23 m away on a JetArm; anything nearer
  than 5 cm or farther than 1 m, or behind the camera, is not that view;
- the white area lies on the table within reach: a desktop arm of this size reaches about 0.35 m, so a world
  translation beyond 0.6 m from the base, or more than 0.1 m above or below the table, is a wrong file;
- calibration.yaml's corrections are small fixes (the vendor's examples: millimetres and a few per cent):
  an offset beyond 5 cm or a scale outside 0.8..1.25 is not a correction but a different mapping.
"""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

import cv2
import numpy as np

if TYPE_CHECKING:
    from armsight.config.calibration_file import CalibrationConfig
    from armsight.config.lab_config import LabRange
    from armsight.config.transform_file import TransformConfig

TAG_DISTANCE_M = (0.05, 1.0)
WORK_AREA_REACH_M = 0.6
WORK_AREA_HEIGHT_M = 0.1
MAX_OFFSET_M = 0.05
SCALE_RANGE = (0.8, 1.25)
GRID_SLACK = 4  # LAB units


def transform_warnings(cfg: TransformConfig) -> list[str]:
    where = cfg.source or "transform.yaml"
    out = []
    t = np.asarray(cfg.tag_t_cam, dtype=float)
    distance = float(np.linalg.norm(t))
    if t[2] <= 0:
        out.append(f"{where}: extristric puts the calibration tag behind the camera (z = {t[2]:.3f} m); "
                   "the wrist camera looks down at it from the observation pose")
    elif not TAG_DISTANCE_M[0] <= distance <= TAG_DISTANCE_M[1]:
        out.append(f"{where}: extristric puts the calibration tag {distance:.3g} m from the camera; from the "
                   f"observation pose it is about 0.23 m (plausible {TAG_DISTANCE_M[0]}..{TAG_DISTANCE_M[1]} m). "
                   "Re-run the extrinsic calibration (armsight calibrate extrinsics)")
    p = np.asarray(cfg.white_area_pose_world, dtype=float)[:3, 3]
    reach = float(np.hypot(p[0], p[1]))
    if reach > WORK_AREA_REACH_M or abs(p[2]) > WORK_AREA_HEIGHT_M:
        out.append(f"{where}: white_area_pose_world puts the work area at ({p[0]:.3g}, {p[1]:.3g}, {p[2]:.3g}) m, "
                   f"out of the arm's reach (it lies on the table within about {WORK_AREA_REACH_M} m of the base)")
    return out


def calibration_warnings(cfg: CalibrationConfig) -> list[str]:
    where = cfg.source or "calibration.yaml"
    out = []
    for section in ("pixel", "kinematics", "depth"):
        corr = getattr(cfg, section)
        offset = np.asarray(corr.offset, dtype=float)
        scale = np.asarray(corr.scale, dtype=float)
        if np.any(np.abs(offset) > MAX_OFFSET_M):
            out.append(f"{where}: {section}.offset {_fmt(offset)} m shifts every position by more than "
                       f"{MAX_OFFSET_M * 100:.0f} cm; a correction is millimetres (is it in mm instead of m?)")
        if np.any((scale < SCALE_RANGE[0]) | (scale > SCALE_RANGE[1])):
            out.append(f"{where}: {section}.scale {_fmt(scale)} stretches positions outside "
                       f"{SCALE_RANGE[0]}..{SCALE_RANGE[1]}; a correction is a few per cent")
    return out


def lab_warnings(ranges: list[LabRange], source: str | None = None) -> list[str]:
    """A range that no colour a camera can produce falls into (OpenCV's 8-bit LAB of every sRGB colour)."""
    where = source or "lab_config.yaml"
    return [f"{where}: color_range_list.{r.name} (min {list(r.lower)}, max {list(r.upper)}) matches no colour "
            "a camera can produce, so it will never be seen; widen it (armsight calibrate colors)"
            for r in ranges if not _range_reachable(r.lower, r.upper)]


@lru_cache(maxsize=1)
def _camera_lab_colours() -> np.ndarray:
    """(N, 3) uint8: the LAB value of every sRGB colour on a grid 4 levels apart (262 144 colours)."""
    levels = np.arange(0, 256, 4, dtype=np.uint8)
    levels[-1] = 255
    b, g, r = np.meshgrid(levels, levels, levels, indexing="ij")
    bgr = np.stack([b, g, r], axis=-1).reshape(1, -1, 3)
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2LAB).reshape(-1, 3)


@lru_cache(maxsize=64)
def _range_reachable(lower: tuple[int, int, int], upper: tuple[int, int, int]) -> bool:
    # Widened by the grid's largest LAB step, so that a narrow box between two grid colours is not taken for
    # an empty one: only a box well away from every camera colour warns.
    lab = _camera_lab_colours().astype(np.int16)
    lo, hi = np.array(lower) - GRID_SLACK, np.array(upper) + GRID_SLACK
    return bool(np.any(np.all((lab >= lo) & (lab <= hi), axis=1)))


def _fmt(v: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"
