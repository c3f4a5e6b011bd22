"""The USB camera's lens distortion in the simulator: the wrist camera renders a wider pinhole image and each
distorted pixel samples it where its ray lands."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from armsight.sim.model.camera import HEIGHT, WIDTH

# The USB camera's plumb-bob distortion (jetarm.md), applied to rendered frames when asked for.
USB_CAMERA_D = np.array([-0.471447, 0.179323, 0.005322, -0.008937, 0.0])


@dataclass(frozen=True)
class DistortionMaps:
    canvas: tuple[int, int]  # (width, height) of the wide pinhole render
    map_x: np.ndarray  # for each distorted output pixel, where to sample the wide render
    map_y: np.ndarray


def distortion_maps(K: np.ndarray, D: np.ndarray) -> DistortionMaps:
    w, h = WIDTH, HEIGHT
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    pts = np.stack([u.ravel(), v.ravel()], axis=-1).reshape(-1, 1, 2)
    # Where each distorted pixel's ray lands in the ideal (pinhole) image with the same K.
    ideal = cv2.undistortPoints(pts, K, D, P=K).reshape(h, w, 2)
    half_w = int(math.ceil(max(K[0, 2] - ideal[..., 0].min(), ideal[..., 0].max() - K[0, 2]))) + 4
    half_h = int(math.ceil(max(K[1, 2] - ideal[..., 1].min(), ideal[..., 1].max() - K[1, 2]))) + 4
    # The wide render is centred on the same optical axis.
    map_x = (ideal[..., 0] - K[0, 2] + half_w).astype(np.float32)
    map_y = (ideal[..., 1] - K[1, 2] + half_h).astype(np.float32)
    return DistortionMaps(canvas=(2 * half_w, 2 * half_h), map_x=map_x, map_y=map_y)
