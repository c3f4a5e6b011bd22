"""numpy frames to and from ``sensor_msgs/msg/Image`` without touching the pixels one by one.

:func:`image_from_array` keeps a reference to the frame (the serializer copies it once, into the payload);
:func:`image_array` gives that frame back as it is (in one process, no copy), or a view of the message's bytes
(for a deserialized message: of the payload itself).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armsight.errors import ConfigError
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.msgs.sensor_msgs import Image
from armsight.wire.msgs.std_msgs import Header

# encoding -> (channels, element dtype)
ENCODINGS: dict[str, tuple[int, str]] = {
    "bgr8": (3, "u1"),
    "rgb8": (3, "u1"),
    "bgra8": (4, "u1"),
    "rgba8": (4, "u1"),
    "mono8": (1, "u1"),
    "8UC1": (1, "u1"),
    "8UC3": (3, "u1"),
    "mono16": (1, "u2"),
    "16UC1": (1, "u2"),
}


def _layout(encoding: str) -> tuple[int, str]:
    try:
        return ENCODINGS[encoding]
    except KeyError:
        raise ConfigError(f"image encoding {encoding!r} is not one of {', '.join(ENCODINGS)}") from None


def image_from_array(frame: np.ndarray, encoding: str = "bgr8", stamp: Time | float | None = None,
                     frame_id: str = "") -> Image:
    """An Image whose ``data`` is ``frame`` itself (HxWxC, or HxW for one channel; 16-bit frames as a uint8 view
    of their bytes), no copy."""
    channels, kind = _layout(encoding)
    dtype = np.dtype(kind)
    want = 2 if channels == 1 else 3
    if frame.ndim == 3 and channels == 1 and frame.shape[2] == 1:
        frame = frame[:, :, 0]
    if frame.ndim != want or (channels > 1 and frame.shape[2] != channels) or frame.dtype != dtype:
        raise ConfigError(f"a {encoding} image needs a {'HxW' if channels == 1 else f'HxWx{channels}'} {dtype} "
                          f"array", value=f"{frame.shape} {frame.dtype}")
    # A strided frame (a crop, a flipped view) stays as it is: in one process nobody copies it, and the
    # serializer makes it contiguous as it copies it into the payload.
    height, width = frame.shape[:2]
    if stamp is None:
        stamp = Time()
    elif not isinstance(stamp, Time):
        stamp = Time.from_seconds(float(stamp))
    big = int(dtype.itemsize > 1 and not np.little_endian)
    data = frame if dtype.itemsize == 1 else frame.view(np.uint8)  # uint8[] on the wire: the bytes, not values
    return Image(Header(stamp, frame_id), height, width, encoding, big, width * channels * dtype.itemsize, data)


def image_array(msg: Image) -> np.ndarray:
    """The pixels of ``msg`` as an HxWxC array (HxW for one channel), a view of its ``data`` (rows padded to
    ``step`` bytes are skipped by the view's strides, not copied)."""
    data: Any = msg.data
    channels, kind = _layout(msg.encoding)
    if type(data) is np.ndarray and kind == "u1" and data.dtype == np.uint8 and data.shape == (
            (msg.height, msg.width) if channels == 1 else (msg.height, msg.width, channels)):
        return data  # the frame itself, as image_from_array put it
    dtype = np.dtype(kind).newbyteorder(">" if msg.is_bigendian else "<")
    flat = data.reshape(-1) if isinstance(data, np.ndarray) else np.frombuffer(data, np.uint8)
    if flat.dtype != np.uint8:
        flat = flat.view(np.uint8)
    row = msg.width * channels * dtype.itemsize
    if msg.step < row or flat.size < msg.step * msg.height:
        raise ConfigError(f"{msg.encoding} image {msg.width}x{msg.height}: step {msg.step} and "
                          f"{flat.size} bytes of data do not hold it")
    rows = flat[: msg.step * msg.height].reshape(msg.height, msg.step)[:, :row]
    pixels = rows.view(dtype)
    return pixels.reshape(msg.height, msg.width) if channels == 1 else pixels.reshape(msg.height, msg.width,
                                                                                        channels)
