"""sensor_msgs: camera images, their calibration and joint states."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from armsight.wire.msgs import array, items
from armsight.wire.msgs.std_msgs import Header
from armsight.wire.registry import Message, message


@message("sensor_msgs/msg/Image")
@dataclass(eq=False)
class Image(Message):
    """``data`` is any buffer of ``step * height`` bytes: a numpy array of any shape (an HxWxC frame goes on the
    wire as it is, with one copy), ``bytes``; deserialized, a flat uint8 view of the payload.
    :mod:`armsight.wire.image` converts from and to HxWxC arrays."""

    header: Header = field(default_factory=Header)
    height: int = 0
    width: int = 0
    encoding: str = ""
    is_bigendian: int = 0
    step: int = 0
    data: Any = array("uint8")


@message("sensor_msgs/msg/RegionOfInterest")
@dataclass(eq=False)
class RegionOfInterest(Message):
    x_offset: int = 0
    y_offset: int = 0
    height: int = 0
    width: int = 0
    do_rectify: bool = False


@message("sensor_msgs/msg/CameraInfo")
@dataclass(eq=False)
class CameraInfo(Message):
    header: Header = field(default_factory=Header)
    height: int = 0
    width: int = 0
    distortion_model: str = ""
    d: np.ndarray = array("float64")
    k: np.ndarray = array("float64", 9)
    r: np.ndarray = array("float64", 9)
    p: np.ndarray = array("float64", 12)
    binning_x: int = 0
    binning_y: int = 0
    roi: RegionOfInterest = field(default_factory=RegionOfInterest)


@message("sensor_msgs/msg/JointState")
@dataclass(eq=False)
class JointState(Message):
    header: Header = field(default_factory=Header)
    name: list[str] = items()
    position: np.ndarray = array("float64")
    velocity: np.ndarray = array("float64")
    effort: np.ndarray = array("float64")
