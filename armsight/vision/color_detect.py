"""Colour recognition exactly as the course defines it.

Per colour: Gaussian blur 3x3 (sigma 3, the course's call), BGR -> LAB, ``inRange`` with the colour's LAB box,
erode then dilate with a 3x3 rectangle, external contours, the largest one, and an area gate (the
recognition app keeps it above 2000 px; sorting keeps blobs inside [500, 7000]). The mask is returned too.

:func:`detect_colors` does the same for several colours from one blur and one LAB conversion.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from armsight.config.lab_config import LabRange
from armsight.vision.blob import Blob, blob_from_contour

RECOGNITION_MIN_AREA = 2000.0
SORTING_AREA_RANGE = (500.0, 7000.0)
BLUR_KSIZE = (3, 3)
BLUR_SIGMA = 3.0
KERNEL = cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3))


@dataclass(frozen=True)
class ColorResult:
    """One colour's answer: the accepted blobs (largest first; at most one when ``largest_only``) and the mask
    after erode/dilate (uint8, 0 or 255, the size of the image passed in)."""

    name: str
    blobs: list[Blob]
    mask: np.ndarray

    @property
    def blob(self) -> Blob | None:
        return self.blobs[0] if self.blobs else None


def blur_to_lab(bgr: np.ndarray, blurred: np.ndarray | None = None, out: np.ndarray | None = None) -> np.ndarray:
    """The course's pre-processing: Gaussian blur 3x3 then BGR -> LAB (uint8). ``blurred`` and ``out``
    (HxWx3 uint8, like ``bgr``) are buffers to write into instead of new images."""
    return cv2.cvtColor(cv2.GaussianBlur(bgr, BLUR_KSIZE, BLUR_SIGMA, dst=blurred), cv2.COLOR_BGR2LAB, dst=out)


def color_mask(lab: np.ndarray, lab_range: LabRange, scratch: np.ndarray | None = None,
               out: np.ndarray | None = None) -> np.ndarray:
    """inRange, then erode and dilate 3x3 (an opening that drops single-pixel noise). ``scratch`` and ``out``
    (HxW uint8) are buffers to write into instead of new images."""
    mask = cv2.inRange(lab, lab_range.lower_array, lab_range.upper_array, dst=scratch)
    # MORPH_OPEN is erode then dilate with the same kernel, in one call
    return cv2.morphologyEx(mask, cv2.MORPH_OPEN, KERNEL, dst=out)


def color_mask_box(lab: np.ndarray, lab_range: LabRange, scratch: np.ndarray, out: np.ndarray
                   ) -> tuple[int, int, int, int] | None:
    """:func:`color_mask` written into ``out`` only inside the box it returns (x, y, w, h), None when no pixel
    is in range: the bounding box of inRange's pixels grown by one, so that the erosion sees the empty pixels
    around them as the whole image's does (and an opening reaches no further than the pixels it opens): inside
    the box ``out`` equals :func:`color_mask` exactly and outside it the mask is zero
    (``out`` there is left as it was). A colour's pixels cover a few percent of the frame: the opening and the
    contours need only that box."""
    cv2.inRange(lab, lab_range.lower_array, lab_range.upper_array, dst=scratch)
    x, y, w, h = cv2.boundingRect(scratch)
    if w == 0:
        return None
    H, W = scratch.shape
    x0, y0, x1, y1 = max(x - 1, 0), max(y - 1, 0), min(x + w + 1, W), min(y + h + 1, H)
    cv2.morphologyEx(scratch[y0:y1, x0:x1], cv2.MORPH_OPEN, KERNEL, dst=out[y0:y1, x0:x1])
    return x0, y0, x1 - x0, y1 - y0


def grid_start(n: int) -> int:
    """Where every third pixel along an axis of ``n`` starts so that every pixel's 3-neighbourhood (cut at the
    image's edges) holds one: 0 when n % 3 == 1 (the last pixel is then on the grid), else 1."""
    return 0 if n % 3 == 1 else 1


def grid_box(grid_mask: np.ndarray, start: tuple[int, int], shape: tuple[int, int]
             ) -> tuple[int, int, int, int] | None:
    """The box (x0, y0, x1, y1), in the image of ``shape`` (H, W), around the grid pixels set in ``grid_mask``
    (every third pixel of every third row from ``start``), grown by three and clipped: where an opened mask can
    be non-zero (:meth:`FrameBuffers.color_mask_box`); None when no grid pixel is set."""
    sx, sy, sw, sh = cv2.boundingRect(grid_mask)
    if sw == 0:
        return None
    H, W = shape
    ox, oy = start
    return (max(ox + 3 * sx - 3, 0), max(oy + 3 * sy - 3, 0), min(ox + 3 * (sx + sw - 1) + 4, W),
            min(oy + 3 * (sy + sh - 1) + 4, H))


@dataclass
class FrameBuffers:
    """Images a per-frame path writes into, kept from frame to frame while the size stays the same: fewer and
    smaller images in the caches. The region is copied into ``lab`` (the filters ran faster on that copy, whose
    rows lie close together, than on the frame's crop, whose rows are a whole frame's width apart), then blurred
    and converted there in place (the same results as into new images: both are per-row filters that keep their
    own row buffers). ``lab`` is not contiguous (see below).

    ``lab`` is a view of rows two pixels longer than the region (never read), so that every third pixel of a
    row can be read as the first of nine channels (:meth:`sample`): the grid :meth:`color_mask_box` tests
    first."""

    lab: np.ndarray  # HxWx3: the region, blurred, in LAB
    scratch: np.ndarray  # HxW: inRange's mask before the opening; once the colours are done, LAB's L channel
    mask: np.ndarray  # HxW
    samples: np.ndarray  # lab at every third row and column from ``start`` (x, y)
    sample_mask: np.ndarray  # samples' inRange
    start: tuple[int, int]
    _grid: np.ndarray  # lab's grid rows, three pixels as one of nine channels

    @staticmethod
    def make(h: int, w: int) -> FrameBuffers:
        padded = np.zeros((h, w + 2, 3), np.uint8)
        ox, oy = grid_start(w), grid_start(h)
        nx, ny = (w - 1 - ox) // 3 + 1, (h - 1 - oy) // 3 + 1
        return FrameBuffers(padded[:, :w], np.empty((h, w), np.uint8), np.empty((h, w), np.uint8),
                            np.empty((ny, nx, 3), np.uint8), np.empty((ny, nx), np.uint8), (ox, oy),
                            padded[oy::3, ox:ox + 3 * nx].reshape(ny, nx, 9))

    def fits(self, image: np.ndarray) -> bool:
        return self.lab.shape == image.shape

    def blur_to_lab(self, bgr: np.ndarray) -> np.ndarray:
        """:func:`blur_to_lab` of ``bgr`` (the buffers' size), in ``lab``."""
        np.copyto(self.lab, bgr)
        return blur_to_lab(self.lab, self.lab, self.lab)

    def sample(self) -> None:
        """``samples`` from ``lab`` (after :meth:`blur_to_lab`)."""
        cv2.mixChannels([self._grid], [self.samples], [0, 0, 1, 1, 2, 2])

    def color_mask_box(self, lab_range: LabRange) -> tuple[int, int, int, int] | None:
        """:func:`color_mask_box` of ``lab`` (after :meth:`sample`) into ``mask``: inside the box (x, y, w, h)
        it returns ``mask`` equals :func:`color_mask` and outside it :func:`color_mask` is zero; None when it is
        zero everywhere. inRange runs on the whole region only at the grid (a ninth of it).

        Why the grid is enough: a pixel the erosion keeps has all of its 3x3 neighbours (those in the image) in
        range, and every such neighbourhood holds a grid pixel (:func:`grid_start`), which is then in range; the
        dilation reaches one pixel further. So the opening is zero farther than two pixels from the grid pixels
        in range, and the box around those grown by three holds it. In the box the mask is worked out exactly:
        the box's edges inside the image are grid lines three pixels past the grid pixels in range, so no pixel
        on them is kept by the erosion (its neighbours in the box would hold a grid pixel in range on that line),
        and the erosion's taking the pixels past them as in range changes nothing.
        """
        lo, hi = lab_range.lower, lab_range.upper  # the bounds as tuples: no arrays made per call
        cv2.inRange(self.samples, lo, hi, dst=self.sample_mask)
        box = grid_box(self.sample_mask, self.start, self.mask.shape)
        if box is None:
            return None
        x0, y0, x1, y1 = box
        inside = self.scratch[y0:y1, x0:x1]
        cv2.inRange(self.lab[y0:y1, x0:x1], lo, hi, dst=inside)
        cv2.morphologyEx(inside, cv2.MORPH_OPEN, KERNEL, dst=self.mask[y0:y1, x0:x1])
        return x0, y0, x1 - x0, y1 - y0


def blobs_in_mask(mask: np.ndarray, min_area: float = 0.0, max_area: float = float("inf"),
                  largest_only: bool = True) -> list[Blob]:
    """External contours of ``mask`` whose area lies in [min_area, max_area], largest first.

    With ``largest_only`` (the course's rule) only the largest contour is considered at all: when it fails
    the gate nothing is returned, even if a smaller one would pass.
    """
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return []
    areas = [cv2.contourArea(c) for c in contours]
    order = sorted(range(len(contours)), key=lambda i: -areas[i])
    if largest_only:
        order = order[:1]
    return [blob_from_contour(contours[i], areas[i]) for i in order if min_area <= areas[i] <= max_area]


def detect_color(bgr: np.ndarray, lab_range: LabRange, min_area: float = RECOGNITION_MIN_AREA,
                 max_area: float = float("inf"), largest_only: bool = True) -> ColorResult:
    """The recognition app's per-frame step for one colour."""
    mask = color_mask(blur_to_lab(bgr), lab_range)
    return ColorResult(lab_range.name, blobs_in_mask(mask, min_area, max_area, largest_only), mask)


def detect_colors(bgr: np.ndarray, ranges: list[LabRange], min_area: float = RECOGNITION_MIN_AREA,
                  max_area: float = float("inf"), largest_only: bool = True,
                  lab: np.ndarray | None = None) -> dict[str, ColorResult]:
    """Several colours from one blur and one LAB conversion (pass ``lab`` when it is already at hand)."""
    if lab is None:
        lab = blur_to_lab(bgr)
    out = {}
    for r in ranges:
        mask = color_mask(lab, r)
        out[r.name] = ColorResult(r.name, blobs_in_mask(mask, min_area, max_area, largest_only), mask)
    return out
