"""color_threshold: the LAB threshold of one colour (--color): the image, its LAB, the mask and what passes."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Self

import cv2
import numpy as np

from armsight.apps import flags
from armsight.apps.base import AppContext, AppSpec, Window
from armsight.apps.vision_app import VisionApp
from armsight.graph import Graph
from armsight.vision.color_detect import blur_to_lab, color_mask


@dataclass(frozen=True)
class Settings(flags.LabFlags):
    color: str = flags.flag("red", "colour of lab_config.yaml (default red)")
    lab_range: Any = flags.derived()  # armsight.config.lab_config.LabRange of the colour

    def resolve(self, ctx: flags.FlagContext) -> Self:
        return replace(self, lab_range=self.colour_range(ctx, self.color))


class ColorThreshold(VisionApp):
    video_window = "result_image"
    WINDOWS = (Window("BGR"), Window("lab_image"), Window("mask"), Window("result_image"))

    def __init__(self, graph: Graph, ctx: AppContext, s: Settings) -> None:
        super().__init__(graph, ctx, "color_threshold")
        self.s = s
        self.mask_fraction = 0.0

    def use_lab_config(self, lab: Any) -> bool:
        self.s = replace(self.s, lab_range=lab.get(self.s.color))
        return True

    def on_image(self, bgr: np.ndarray, info: Any, stamp: float) -> None:
        lab = blur_to_lab(bgr)
        mask = color_mask(lab, self.s.lab_range)
        self.mask_fraction = float(np.count_nonzero(mask)) / mask.size
        self.show("BGR", bgr)
        self.show("lab_image", lab)
        self.show("mask", mask)
        self.show("result_image", cv2.bitwise_and(bgr, bgr, mask=mask))

    def summary(self) -> dict[str, Any]:
        return {"app": "color_threshold", "color": self.s.color, "frames": self.frames,
                "lab_min": list(self.s.lab_range.lower), "lab_max": list(self.s.lab_range.upper),
                "mask_fraction": round(self.mask_fraction, 5)}


SPEC = AppSpec(name="color_threshold", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: ColorThreshold(g, ctx, s), settings_type=Settings, needs_arm=False,
               default_duration=2.0)
