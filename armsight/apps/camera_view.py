"""camera_view: show the wrist camera (the course's first program), at the observation pose."""

from __future__ import annotations

from typing import Any

import numpy as np

from armsight.apps.base import AppContext, AppSpec, Window
from armsight.apps.vision_app import VisionApp
from armsight.graph import Graph


class CameraView(VisionApp):
    video_window = "BGR"
    WINDOWS = (Window("BGR"),)

    def on_image(self, bgr: np.ndarray, info: Any, stamp: float) -> None:
        self.show("BGR", bgr)
        if self.frames == 1:
            h, w = bgr.shape[:2]
            self.report(f"camera: {w}x{h} at t={stamp:.2f}s", width=w, height=h)

    def summary(self) -> dict[str, Any]:
        return {"app": "camera_view", "frames": self.frames}


def _create(graph: Graph, ctx: AppContext, settings: Any) -> CameraView:
    return CameraView(graph, ctx, "camera_view")


SPEC = AppSpec(name="camera_view", summary=__doc__.splitlines()[0], create=_create, needs_arm=False,
               default_duration=2.0)
