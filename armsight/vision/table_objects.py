"""What a table-top app sees of a block: :class:`TableObject` (its top face in pixels, its centre and yaw on
the table), the :class:`ObjectDetector` interface the sorting loop runs over, and :class:`BlockDetector`,
the colour and tag blocks of :mod:`armsight.vision.sorting_detector` turned into table objects.

Another kind of object needs only another ``ObjectDetector``: anything whose ``detect(bgr)`` returns
table objects.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from armsight.config.catalogue import Catalogue, default_catalogue
from armsight.vision.sorting_detector import Detection, SortingDetector, SortingDetectorConfig


@dataclass(frozen=True)
class TableObject:
    """One object located on the table."""

    label: str
    kind: str  # "color" or "tag"
    center_px: tuple[float, float]  # the top face's centre, image pixels
    angle_deg: float  # the top face's image angle
    corners_px: tuple[tuple[float, float], ...]  # the top face's corners, image pixels
    position: tuple[float, float, float]  # the block's centre, world frame (m)
    yaw_deg: float  # the top face's world yaw, degrees


class ObjectDetector(Protocol):
    """One frame (BGR) in, the objects in the work area out."""

    def detect(self, bgr: np.ndarray) -> list[TableObject]: ...


class PointCorrection(Protocol):
    def apply(self, p: np.ndarray) -> np.ndarray: ...


def fold_yaw_deg(yaw_deg: float) -> float:
    """A cube's yaw folded into [-45, 45): its four faces look alike."""
    return (float(yaw_deg) + 45.0) % 90.0 - 45.0


def table_objects(detections: list[Detection], block_size: float, tag_size: float,
                  correction: PointCorrection | None = None) -> list[TableObject]:
    """Detections located on the table (the others dropped) as table objects: the block's centre from its
    top face's (``correction``, calibration.yaml's pixel correction, applied first), a tag block's corners
    scaled out from the tag to the block's top face, the world yaw folded into [-45, 45)."""
    out = []
    for d in detections:
        if d.p_world is None:
            continue
        top = np.asarray(d.p_world, dtype=float)
        if correction is not None:
            top = correction.apply(top)
        corners = np.asarray(d.corners, dtype=float).reshape(-1, 2)
        if d.is_tag:
            # The block's top face, not the smaller tag printed on it: what a gripper would touch.
            c = np.asarray(d.center, dtype=float)
            corners = c + (corners - c) * (block_size / tag_size)
        yaw = fold_yaw_deg(d.world_yaw_deg) if d.world_yaw_deg is not None else 0.0
        out.append(TableObject(
            label=d.label, kind="tag" if d.is_tag else "color",
            center_px=(float(d.center[0]), float(d.center[1])), angle_deg=float(d.yaw_deg),
            corners_px=tuple((float(a), float(b)) for a, b in corners),
            position=(float(top[0]), float(top[1]), float(top[2]) - block_size / 2), yaw_deg=yaw))
    return out


class BlockDetector:
    """Colour blocks and tag blocks, one pass over the frame (:class:`SortingDetector`), as table objects."""

    def __init__(self, lab: Any, mapping: Any, labels: tuple[str, ...] | None = None,
                 correction: PointCorrection | None = None, catalogue: Catalogue | None = None) -> None:
        cat = catalogue or default_catalogue()
        labels = cat.labels if labels is None else labels
        config = SortingDetectorConfig(colors=tuple(c for c in labels if c in cat.color_labels),
                                       tags=tuple(t for t in labels if t in cat.tag_labels), catalogue=cat)
        self.detector = SortingDetector(lab, mapping, config)
        self.config = self.detector.config  # with the catalogue's defaults filled in
        self.correction = correction

    @property
    def roi(self) -> Any:
        return self.detector.roi

    def detect(self, bgr: np.ndarray) -> list[TableObject]:
        return table_objects(self.detector.detect(bgr), self.config.block_size, self.config.tag_size,
                             self.correction)
