"""The work area's image region: where the sorting app looks for blocks.

The white work area's four corners, raised by the block height (a block's top face is what the camera sees
farthest out), are projected with the camera and its pose (a :class:`armsight.geometry.table_mapping.TableMapping`:
simulated, calibrated, or the vendor's transform.yaml turned into a pose); the region is their bounding box
plus a margin, clipped to the image.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armsight.geometry.table_mapping import TableMapping
from armsight.geometry.work_area import work_area_corners


@dataclass(frozen=True)
class Roi:
    """A region of the image: its bounding box (x, y, w, h) and the projected polygon (N, 2) inside it."""

    x: int
    y: int
    w: int
    h: int
    polygon: np.ndarray

    @property
    def box(self) -> tuple[int, int, int, int]:
        return self.x, self.y, self.w, self.h

    @property
    def slices(self) -> tuple[slice, slice]:
        return slice(self.y, self.y + self.h), slice(self.x, self.x + self.w)

    def contains(self, px: float, py: float) -> bool:
        return self.x <= px < self.x + self.w and self.y <= py < self.y + self.h

    def crop(self, image: np.ndarray) -> np.ndarray:
        return image[self.y:self.y + self.h, self.x:self.x + self.w]


def work_area_roi(mapping: TableMapping, corners_world: np.ndarray | None = None,
                  *, block_height: float, margin_px: int = 8) -> Roi:
    """The region that holds the work area raised by ``block_height`` (and the area itself at table height,
    so a block's lower side faces are kept as well), clipped to the camera's image."""
    c = work_area_corners() if corners_world is None else np.asarray(corners_world, dtype=float)
    raised = c + np.array([0.0, 0.0, block_height])
    px = mapping.world_to_pixel(np.vstack([c, raised]))
    W, H = mapping.camera.width, mapping.camera.height
    x0 = int(np.clip(np.floor(px[:, 0].min()) - margin_px, 0, W))
    y0 = int(np.clip(np.floor(px[:, 1].min()) - margin_px, 0, H))
    x1 = int(np.clip(np.ceil(px[:, 0].max()) + margin_px + 1, 0, W))
    y1 = int(np.clip(np.ceil(px[:, 1].max()) + margin_px + 1, 0, H))
    return Roi(x0, y0, x1 - x0, y1 - y0, px[4:])
