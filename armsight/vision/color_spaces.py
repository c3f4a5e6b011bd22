"""Colour-space conversions from BGR (OpenCV's order) and the labelled side-by-side panel of the colour-space app.

Every conversion returns uint8 images in OpenCV's 8-bit conventions (LAB: L scaled to 0..255, a and b offset
by 128; HSV: H in 0..179). GRAY is single-channel; ``panel`` shows it as three equal channels.
"""

from __future__ import annotations

import cv2
import numpy as np

SPACES = ("BGR", "RGB", "LAB", "HSV", "YCrCb", "GRAY")

_CODES = {
    "RGB": cv2.COLOR_BGR2RGB,
    "LAB": cv2.COLOR_BGR2LAB,
    "HSV": cv2.COLOR_BGR2HSV,
    "YCrCb": cv2.COLOR_BGR2YCrCb,
    "GRAY": cv2.COLOR_BGR2GRAY,
}
_BACK = {
    "RGB": cv2.COLOR_RGB2BGR,
    "LAB": cv2.COLOR_LAB2BGR,
    "HSV": cv2.COLOR_HSV2BGR,
    "YCrCb": cv2.COLOR_YCrCb2BGR,
    "GRAY": cv2.COLOR_GRAY2BGR,
}


def _check_space(space: str) -> None:
    if space not in SPACES:
        from armsight.errors import ConfigError

        raise ConfigError(f"unknown colour space; known: {', '.join(SPACES)}", key="space", value=space)


def convert(bgr: np.ndarray, space: str) -> np.ndarray:
    """``bgr`` (HxWx3 uint8) in ``space``; "BGR" returns the input itself (no copy)."""
    _check_space(space)
    if space == "BGR":
        return bgr
    return cv2.cvtColor(bgr, _CODES[space])


def to_bgr(image: np.ndarray, space: str) -> np.ndarray:
    """Back to BGR from ``space``."""
    _check_space(space)
    if space == "BGR":
        return image
    return cv2.cvtColor(image, _BACK[space])


def bgr_to_rgb(bgr: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def bgr_to_lab(bgr: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2LAB)


def bgr_to_hsv(bgr: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)


def bgr_to_ycrcb(bgr: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2YCrCb)


def bgr_to_gray(bgr: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)


def _as_tile(img: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    if (img.shape[1], img.shape[0]) != size:
        img = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
    return img


def panel(images: list[np.ndarray], labels: list[str] | None = None, columns: int = 3,
          tile_width: int | None = None) -> np.ndarray:
    """Tiles of equal size in a grid, each with its label in the top-left corner (BGR uint8).

    Channels are shown raw (a LAB image shows L, a, b as if they were B, G, R), which is what the course's
    colour-space app displays. Tiles are scaled to ``tile_width`` (default: the first image's width).
    """
    if not images:
        raise ValueError("panel needs at least one image")
    h0, w0 = images[0].shape[:2]
    tw = tile_width or w0
    th = int(round(h0 * tw / w0))
    tiles = [_as_tile(im, (tw, th)).copy() for im in images]
    scale = max(0.4, tw / 640.0)
    for tile, label in zip(tiles, labels or [], strict=False):
        cv2.putText(tile, label, (8, int(28 * scale)), cv2.FONT_HERSHEY_SIMPLEX, 0.8 * scale, (0, 0, 0),
                    max(2, int(4 * scale)), cv2.LINE_AA)
        cv2.putText(tile, label, (8, int(28 * scale)), cv2.FONT_HERSHEY_SIMPLEX, 0.8 * scale, (255, 255, 255),
                    max(1, int(2 * scale)), cv2.LINE_AA)
    rows = -(-len(tiles) // columns)
    out = np.zeros((rows * th, min(columns, len(tiles)) * tw, 3), np.uint8)
    for i, tile in enumerate(tiles):
        r, c = divmod(i, columns)
        out[r * th:(r + 1) * th, c * tw:(c + 1) * tw] = tile
    return out


def color_space_panel(bgr: np.ndarray, spaces: tuple[str, ...] = SPACES, columns: int = 3,
                      tile_width: int | None = None) -> np.ndarray:
    """The colour-space app's view: ``bgr`` in every space, side by side, labelled."""
    return panel([convert(bgr, s) for s in spaces], list(spaces), columns=columns, tile_width=tile_width)
