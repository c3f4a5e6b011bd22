"""OpenCV's 8-bit BGR -> LAB looked up per pixel instead of converted: for every one of the 2^24 BGR colours its
L, and whether its LAB lies in each of a set of colour boxes, tabulated once.

Why: the sorting detector needs L on the whole region (the tags' image) but the colour boxes' tests only at every
third pixel and then in the boxes around the hits (:class:`LookupBuffers`), while ``cvtColor`` works out all
three channels of every pixel (about half a millisecond a frame). A lookup is one gather per pixel.

The tables are ``cvtColor``'s and ``inRange``'s own answers on every colour (built in 256 slices, one per red
value), so a lookup gives exactly what converting gives: the conversion is per pixel, a pixel's LAB a function of
its BGR alone (``tests/vision/test_lab_lookup.py`` checks every colour against a conversion of another layout).

A colour's index is ``R << 16 | G << 8 | B``: the pixel of a BGRA image (alpha 255) read as a little-endian
uint32, less alpha's ``255 << 24`` (one numpy pass, which also widens it to the index type ``np.take`` wants).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from concurrent.futures import Future
from dataclasses import dataclass

import cv2
import numpy as np

from armsight.config.lab_config import LabRange
from armsight.vision.color_detect import BLUR_KSIZE, BLUR_SIGMA, KERNEL, grid_box, grid_start

N_COLOURS = 1 << 24
ALPHA_WORD = 255 << 24  # a BGRA pixel's alpha 255, as the uint32 it is part of
BITS = 8  # colour boxes per class byte
MAX_BOXES = 3 * BITS  # an entry is at most a uint32: L and three class bytes
# the index arithmetic reads a BGRA pixel as a little-endian word
USABLE = bool(np.little_endian)

Box = tuple[tuple[int, int, int], tuple[int, int, int]]  # (lower, upper) LAB


@dataclass(frozen=True, eq=False)
class LabTables:
    """One entry per colour index, its bytes (little-endian): byte 0 LAB's L, byte ``1 + k // 8`` the class bits,
    bit ``k % 8`` set when the colour's LAB lies in box k (``inRange``'s inclusive test). One lookup gives a pixel
    both (uint16 entries for up to eight boxes, uint32 for up to 24)."""

    entries: np.ndarray  # (2^24,) uint16 or uint32
    boxes: tuple[Box, ...]

    @property
    def n_bytes(self) -> int:
        return self.entries.dtype.itemsize

    @staticmethod
    def member_lut(k: int) -> np.ndarray:
        """(256,) uint8 for ``cv2.LUT``: a class byte -> 255 when box k's bit is set, else 0 (inRange's values)."""
        return _BIT_LUTS[k % BITS]


def _bit_luts() -> tuple[np.ndarray, ...]:
    v = np.arange(256)
    return tuple(np.where(v & (1 << b), 255, 0).astype(np.uint8) for b in range(BITS))


_BIT_LUTS = _bit_luts()


KEPT = 2  # sets of tables kept for the process (32 MB each for up to eight boxes)
_builds: dict[tuple[Box, ...], Future] = {}  # by boxes, oldest first
_builds_lock = threading.Lock()


def lab_tables(ranges: Sequence[LabRange]) -> LabTables | None:
    """The tables of these colour boxes (by value: names do not matter), built at the first call for them (a
    tenth to a quarter of a second, over a second on a loaded machine) and kept for the process (the last
    :data:`KEPT` sets); None for more than :data:`MAX_BOXES` boxes. Waits for a build under way."""
    return lab_tables_soon(ranges).result()


def lab_tables_soon(ranges: Sequence[LabRange]) -> Future:
    """:func:`lab_tables` without waiting: a future of them, built on a thread of its own (OpenCV lets go of the
    GIL), so that whoever asks (an app's first frame, a new lab_config while a run goes on) is not held up for
    the build: an app would miss its camera frames and its clock meanwhile."""
    boxes = tuple((tuple(r.lower), tuple(r.upper)) for r in ranges)
    with _builds_lock:
        future = _builds.get(boxes)
        if future is not None:
            return future
        future = Future()
        _builds[boxes] = future
        while len(_builds) > KEPT:
            del _builds[next(iter(_builds))]
    if len(boxes) > MAX_BOXES:
        future.set_result(None)
    else:
        # Not a daemon: a daemon thread inside OpenCV when the interpreter shuts down is aborted, process and all
        # (exit waits for the build instead).
        threading.Thread(target=_build, args=(boxes, future), name="lab-tables").start()
    return future


def _build(boxes: tuple[Box, ...], future: Future) -> None:
    future.set_running_or_notify_cancel()
    try:
        future.set_result(_tables(boxes))
    except BaseException as exc:  # handed to whoever waits for the tables
        future.set_exception(exc)


def _tables(boxes: tuple[Box, ...]) -> LabTables:
    n_bytes = 2 if len(boxes) <= BITS else 4
    entries = np.empty((256, 256, 256, n_bytes), np.uint8)
    # one slice per red value: blue along the rows, green down the columns (index r << 16 | g << 8 | b)
    bgr = np.empty((256, 256, 3), np.uint8)
    bgr[..., 0] = np.arange(256, dtype=np.uint8)[None, :]
    bgr[..., 1] = np.arange(256, dtype=np.uint8)[:, None]
    lab = np.empty_like(bgr)
    planes = [np.zeros((256, 256), np.uint8) for _ in range(n_bytes)]
    inside = np.empty((256, 256), np.uint8)
    for r in range(256):
        bgr[..., 2] = r
        cv2.cvtColor(bgr, cv2.COLOR_BGR2LAB, dst=lab)
        cv2.extractChannel(lab, 0, dst=planes[0])
        for k, (lo, hi) in enumerate(boxes):
            c = planes[1 + k // BITS]
            if k % BITS == 0:  # a class byte's first box: its bit written, the others cleared
                cv2.inRange(lab, lo, hi, dst=c)
                cv2.bitwise_and(c, 1, dst=c)
                continue
            cv2.inRange(lab, lo, hi, dst=inside)
            cv2.bitwise_and(inside, 1 << (k % BITS), dst=inside)
            cv2.bitwise_or(c, inside, dst=c)
        cv2.merge(planes, dst=entries[r])
    dtype = np.dtype("<u2") if n_bytes == 2 else np.dtype("<u4")
    return LabTables(entries.reshape(-1).view(dtype), boxes)


def colour_index(bgra: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Each pixel's colour index (R << 16 | G << 8 | B) of a BGRA image (alpha 255), into ``out`` (HxW intp)."""
    return np.subtract(bgra.view(np.uint32)[..., 0], ALPHA_WORD, out=out, casting="unsafe")


@dataclass
class LookupBuffers:
    """What the sorting detector's per-frame path writes into, kept while the region's size stays the same: the
    region blurred (the course's blur), each pixel's colour index and table entry, and L of every pixel.

    :meth:`color_mask_box` is :meth:`armsight.vision.color_detect.FrameBuffers.color_mask_box` with the colour
    test looked up: the same grid (every third pixel of every third row from ``start``,
    :func:`~armsight.vision.color_detect.grid_start`), the same box, the same mask in it.

    ``index`` and ``entries`` have rows two pixels longer than the region (index 0 there, never used), so that
    every third entry of a row can be read as the first of three (:meth:`load`: the grid's class bytes in one
    call); the class bytes of a box are read from the entries where they lie."""

    blurred: np.ndarray  # HxWx3, the region blurred (the filter reads the frame's crop where it lies)
    bgra: np.ndarray  # HxWx4, ``blurred`` with alpha 255
    index: np.ndarray  # Hx(W+2) intp
    entries: np.ndarray  # Hx(W+2)xB uint8: the tables' entries' bytes (B = 2 or 4)
    gray: np.ndarray  # HxW uint8: LAB's L of ``blurred`` (contiguous, for the tag detector)
    grid_classes: list[np.ndarray]  # (ny, nx) uint8 per class byte: the grid's
    sample_mask: np.ndarray  # (ny, nx): one box's grid test
    scratch: np.ndarray  # HxW: the box's test before the opening
    mask: np.ndarray  # HxW: the opened mask, valid inside the box color_mask_box returned
    start: tuple[int, int]
    tables: LabTables
    _grid: np.ndarray  # (ny, nx, 3 B) view of ``entries``: the grid's entries, each the first of three

    @staticmethod
    def make(h: int, w: int, tables: LabTables) -> LookupBuffers:
        ox, oy = grid_start(w), grid_start(h)
        nx, ny = (w - 1 - ox) // 3 + 1, (h - 1 - oy) // 3 + 1
        n_bytes = tables.n_bytes
        entries = np.zeros((h, w + 2, n_bytes), np.uint8)

        def plane() -> np.ndarray:
            return np.empty((h, w), np.uint8)

        return LookupBuffers(np.empty((h, w, 3), np.uint8), np.empty((h, w, 4), np.uint8),
                             np.zeros((h, w + 2), np.intp), entries, plane(),
                             [np.empty((ny, nx), np.uint8) for _ in range(n_bytes - 1)], np.empty((ny, nx), np.uint8),
                             plane(), plane(), (ox, oy), tables,
                             entries[oy::3, ox:ox + 3 * nx].reshape(ny, nx, 3 * n_bytes))

    def fits(self, image: np.ndarray, tables: LabTables) -> bool:
        return self.blurred.shape == image.shape and self.tables is tables

    def load(self, bgr: np.ndarray) -> None:
        """Blur ``bgr`` (the buffers' size), index its colours, look their entries up; L and the grid's classes."""
        # straight from the crop: a copy first (for rows that lie close together) cost more than it saved
        cv2.GaussianBlur(bgr, BLUR_KSIZE, BLUR_SIGMA, dst=self.blurred)
        cv2.cvtColor(self.blurred, cv2.COLOR_BGR2BGRA, dst=self.bgra)
        w = self.gray.shape[1]
        colour_index(self.bgra, self.index[:, :w])
        # mode="wrap": every index is in range by construction (nothing wraps); the default mode's bounds check
        # costs more
        np.take(self.tables.entries, self.index, out=self.entries.view(self.tables.entries.dtype)[..., 0],
                mode="wrap")
        cv2.extractChannel(self.entries[:, :w], 0, dst=self.gray)
        for j, c in enumerate(self.grid_classes):
            cv2.extractChannel(self._grid, 1 + j, dst=c)

    def color_mask_box(self, k: int) -> tuple[int, int, int, int] | None:
        """Box k's mask (inRange, then the opening) into ``mask`` inside the box (x, y, w, h) it returns, None when
        it is zero everywhere: see :meth:`armsight.vision.color_detect.FrameBuffers.color_mask_box` for why the
        grid's hits bound it."""
        lut = LabTables.member_lut(k)
        cv2.LUT(self.grid_classes[k // BITS], lut, dst=self.sample_mask)
        box = grid_box(self.sample_mask, self.start, self.mask.shape)
        if box is None:
            return None
        x0, y0, x1, y1 = box
        inside = self.scratch[y0:y1, x0:x1]
        cv2.extractChannel(self.entries[y0:y1, x0:x1], 1 + k // BITS, dst=inside)
        cv2.LUT(inside, lut, dst=inside)
        cv2.morphologyEx(inside, cv2.MORPH_OPEN, KERNEL, dst=self.mask[y0:y1, x0:x1])
        return x0, y0, x1 - x0, y1 - y0
