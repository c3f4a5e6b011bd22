"""The shape of the camera-driven apps: go to the observation pose (when there is an arm), subscribe to the
image and its camera info, and handle each frame in ``on_image``."""

from __future__ import annotations

from collections.abc import Generator
from typing import Any

import numpy as np

from armsight.apps.base import App, AppContext
from armsight.geometry.camera_model import CameraModel
from armsight.graph import Graph
from armsight.graph import names as N
from armsight.graph.messages import CameraInfo, Image, camera_model, image_array


class VisionApp(App):
    """Subclasses implement ``on_image(bgr, info, stamp)``; ``self.frames`` counts handled frames."""

    observe_pose = True  # move to the observation pose before looking
    move_time = 1.0

    def __init__(self, graph: Graph, ctx: AppContext, name: str) -> None:
        super().__init__(graph, ctx, name)
        self.frames = 0
        self.camera_info: CameraModel | None = None  # once the first camera-info message arrives
        self._image_sub = None
        self._info_sub = self.create_subscription(CameraInfo, N.CAMERA_INFO, self._on_info)

    def start(self) -> None:
        self.create_task(self._enter(), "enter")

    def _enter(self) -> Generator[float, None, None]:
        if self.observe_pose and self.has_arm():
            poses = self.profile.poses
            yield from self.go_to(poses.observation, self.move_time, gripper=self.profile.gripper.open_pulse,
                                  settle=0.2)
        self.watch(True)

    def watch(self, on: bool) -> None:
        """Subscribe to the image (or stop, so the camera does not render for nothing)."""
        if on and self._image_sub is None:
            self._image_sub = self.create_subscription(Image, N.IMAGE_RAW, self._on_image)
        elif not on and self._image_sub is not None:
            self.destroy_subscription(self._image_sub)
            self._image_sub = None

    def _on_info(self, msg: CameraInfo) -> None:
        self.camera_info = camera_model(msg)

    def _on_image(self, msg: Image) -> None:
        self.frames += 1
        self.on_image(image_array(msg), self.camera_info, msg.header.stamp_s)

    def on_image(self, bgr: np.ndarray, info: Any, stamp: float) -> None:
        raise NotImplementedError
