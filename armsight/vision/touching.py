"""Two same-colour blocks that touch come out of the mask as one blob; split them without a neural network.

The vendor separates block tops with HED (a CNN). Two classical ways are here, both using the known block
size:

- with a camera model (the sorting path): :class:`armsight.vision.top_face.TopFaceFitter` fits one square, a
  face-to-face pair, or two neighbours with their own yaws, all of the known size, to the blob's outline on
  the top-face plane and keeps what explains the outline (see ``top_face``'s docstring).
- without one (any image, e.g. the recognition apps): :func:`split_by_size` compares the blob's area with
  the expected area of one block at that point and cuts a blob of about twice that area across the long
  axis of its minimum-area rectangle; :func:`split_by_watershed` separates blocks that meet at a corner or
  at an angle, where the distance transform has one peak per block.

``bench vision`` measures the first on simulated frames (``touching_split_rate``); the tests cover all three.
"""

from __future__ import annotations

import cv2
import numpy as np

from armsight.vision.blob import Blob, blob_from_contour


def expected_block_area_px(side_m: float, distance_m: float, f_px: float) -> float:
    """A cube's top face seen square-on from ``distance_m``: (f * side / distance)^2 pixels."""
    return float((f_px * side_m / distance_m) ** 2)


def block_count_by_area(area_px: float, single_area_px: float, max_count: int = 4) -> int:
    """How many blocks a blob of ``area_px`` most likely holds (at least 1)."""
    return int(np.clip(np.round(area_px / single_area_px), 1, max_count))


def split_by_size(blob: Blob, single_area_px: float, ratio_lo: float = 1.6, ratio_hi: float = 2.6) -> list[Blob]:
    """One blob, or its two halves across the long axis when its area is about twice a single block's.

    The halves are cut from the blob's own contour, so each carries a contour, rectangle and yaw of its own.
    """
    ratio = blob.area / single_area_px
    if not ratio_lo <= ratio <= ratio_hi:
        return [blob]
    (cx, cy), (w, h), ang = blob.rect
    axis_deg = ang if w >= h else ang + 90.0
    ux, uy = np.cos(np.radians(axis_deg)), np.sin(np.radians(axis_deg))
    x0, y0, bw, bh = cv2.boundingRect(blob.contour)
    mask = np.zeros((bh + 2, bw + 2), np.uint8)
    cv2.drawContours(mask, [blob.contour - (x0 - 1, y0 - 1)], -1, 255, -1)
    yy, xx = np.mgrid[0:bh + 2, 0:bw + 2]
    side = ((xx + x0 - 1 - cx) * ux + (yy + y0 - 1 - cy) * uy) >= 0
    out = []
    for half in (side, ~side):
        m = np.where(half, mask, 0).astype(np.uint8)
        cs, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if not cs:
            return [blob]
        c = max(cs, key=cv2.contourArea) + (x0 - 1, y0 - 1)
        out.append(blob_from_contour(c.astype(np.int32)))
    return out


def split_by_watershed(mask: np.ndarray, single_side_px: float, min_peak_fraction: float = 0.35) -> list[Blob]:
    """Blobs of a binary mask with touching blocks separated: one marker per distance-transform peak of at
    least ``min_peak_fraction`` of a block's side, then watershed on the distance map."""
    dist = cv2.distanceTransform((mask > 0).astype(np.uint8), cv2.DIST_L2, 5)
    r = max(3, int(single_side_px * 0.35))
    peaks = (dist >= cv2.dilate(dist, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1)))) & \
        (dist >= min_peak_fraction * single_side_px)
    n, markers = cv2.connectedComponents(peaks.astype(np.uint8))
    if n <= 2:
        cs, _ = cv2.findContours((mask > 0).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        return [blob_from_contour(c) for c in cs]
    from skimage.segmentation import watershed  # flooding by height; cv2.watershed floods by colour gradient

    labels = watershed(-dist, markers, mask=mask > 0)
    out = []
    for lab in range(1, n):
        m = (labels == lab).astype(np.uint8)
        cs, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        if cs:
            out.append(blob_from_contour(max(cs, key=cv2.contourArea)))
    return out
