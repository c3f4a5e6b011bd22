"""Frames and camera info as every camera source (simulated or real) delivers them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class CameraInfo:
    """What sensor_msgs/CameraInfo carries that we use: size, K (3x3) and plumb-bob D (5,)."""

    width: int
    height: int
    K: np.ndarray
    D: np.ndarray = field(default_factory=lambda: np.zeros(5))
    distortion_model: str = "plumb_bob"
    frame_id: str = "depth_cam_color_frame"

    @property
    def fx(self) -> float:
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        return float(self.K[1, 2])


@dataclass
class Frame:
    """A colour image (BGR, uint8, HxWx3, OpenCV's order) with its camera info and capture time (s)."""

    image: np.ndarray
    info: CameraInfo
    stamp: float
    seq: int = 0


@runtime_checkable
class CameraSource(Protocol):
    """Anything that yields frames: the simulator's wrist camera, a USB camera, a video, a folder."""

    def read(self) -> Frame | None:
        """The next frame, or None when the source has ended."""
        ...

    def close(self) -> None: ...
