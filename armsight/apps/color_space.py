"""color_space: the wrist image in BGR, RGB, LAB, HSV, YCrCb and grey, side by side."""

from __future__ import annotations

from typing import Any

import numpy as np

from armsight.apps.base import AppSpec, Window
from armsight.apps.vision_app import VisionApp
from armsight.vision.color_spaces import SPACES, color_space_panel, convert


class ColorSpace(VisionApp):
    video_window = "color_space"
    WINDOWS = (Window("BGR"), *(Window(f"{space.lower()}_image") for space in SPACES[1:]), Window("color_space"))

    def on_image(self, bgr: np.ndarray, info: Any, stamp: float) -> None:
        self.show("BGR", bgr)
        for space in SPACES[1:]:
            self.show(f"{space.lower()}_image", convert(bgr, space))
        self.show("color_space", color_space_panel(bgr, tile_width=320))

    def summary(self) -> dict[str, Any]:
        return {"app": "color_space", "frames": self.frames, "spaces": list(SPACES)}


SPEC = AppSpec(name="color_space", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: ColorSpace(g, ctx, "color_space"), needs_arm=False, default_duration=2.0)
