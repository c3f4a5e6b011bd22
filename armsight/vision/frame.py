"""Frames as every camera source (simulated or real) delivers them: the image, its camera, the time."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from armsight.geometry.camera_model import CameraModel


@dataclass
class Frame:
    """A colour image (BGR, uint8, HxWx3, OpenCV's order) with the camera that took it (intrinsics,
    distortion and size for this image) and its capture time (s)."""

    image: np.ndarray
    info: CameraModel
    stamp: float
    seq: int = 0


@runtime_checkable
class CameraSource(Protocol):
    """Anything that yields frames: the simulator's wrist camera, a USB camera, a video, a folder."""

    def read(self) -> Frame | None:
        """The next frame, or None when the source has ended."""
        ...

    def close(self) -> None: ...
