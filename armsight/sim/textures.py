"""Textures drawn at build time (never downloaded): AprilTags with their white margin, and a face photo.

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
