"""Textures drawn at build time (never downloaded): AprilTags with their white margin, a chessboard, and a face
photo.

Every function returns PNG bytes for MuJoCo's asset table. In a 2D texture on a box face the image's
columns run along the face's local +x and its rows along local -y (the image appears upright when the face
is seen from outside with local y up).
"""

from __future__ import annotations

import cv2
import numpy as np

from armsight.errors import ConfigError

# tag36h11: 6x6 data bits inside a one-cell black border, 8 cells across the black square.
_TAG_CELLS = 8


def tag_image(tag_id: int, tag_size: float, face_size: float, cell_px: int = 24) -> np.ndarray:
    """A square grey image of a ``face_size`` square whose centre holds the ``tag_size`` black-edged tag."""
    if not 0 < tag_size <= face_size:
        raise ConfigError("tag must fit on its face", key="tag_size", value=tag_size)
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    tag_px = _TAG_CELLS * cell_px
    tag = cv2.aruco.generateImageMarker(dictionary, int(tag_id), tag_px, borderBits=1)
    face_px = int(round(tag_px * face_size / tag_size))
    margin = (face_px - tag_px) // 2
    face_px = tag_px + 2 * margin
    img = np.full((face_px, face_px), 255, np.uint8)
    img[margin:margin + tag_px, margin:margin + tag_px] = tag
    return img


def chessboard_image(cols: int, rows: int, margin_squares: float = 1.0, texels_per_square: int = 128,
                     black: int = 20, white: int = 235) -> np.ndarray:
    """A grey chessboard of ``cols`` x ``rows`` inner corners ((cols+1) x (rows+1) squares), the top-left square
    black, in a white margin ``margin_squares`` wide.

    Square edges fall on texel edges and the texels per square are a power of two, so MuJoCo's mipmaps (each
    level averages 2x2 texels) keep every edge on a texel edge down to one texel per square: the filtered
    edge is a symmetric ramp and a corner stays where it is drawn.
    """
    if cols < 2 or rows < 2:
        raise ConfigError("a chessboard needs at least 2x2 inner corners", key="pattern", value=(cols, rows))
    if texels_per_square < 1 or texels_per_square & (texels_per_square - 1):
        raise ConfigError("texels per square must be a power of two", key="texels_per_square",
                          value=texels_per_square)
    t = texels_per_square
    m = int(round(margin_squares * t))
    j, i = np.mgrid[0:rows + 1, 0:cols + 1]
    squares = np.where((i + j) % 2 == 0, black, white).astype(np.uint8)
    img = np.full(((rows + 1) * t + 2 * m, (cols + 1) * t + 2 * m), white, np.uint8)
    img[m:m + (rows + 1) * t, m:m + (cols + 1) * t] = np.kron(squares, np.ones((t, t), np.uint8))
    return img


def png_bytes(img: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()


def face_image() -> np.ndarray:
    """The astronaut's face from scikit-image's sample photo, as BGR, with a white frame."""
    from skimage import data

    rgb = data.astronaut()
    crop = rgb[20:220, 150:320]  # the face and a little hair and collar
    bgr = cv2.cvtColor(crop, cv2.COLOR_RGB2BGR)
    h, w = bgr.shape[:2]
    pad = 16
    canvas = np.full((h + 2 * pad, w + 2 * pad, 3), 245, np.uint8)
    canvas[pad:pad + h, pad:pad + w] = bgr
    return canvas
