"""color_recognition: find the largest blob of one colour (--color), draw it, publish /color_detection/result_image."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import cv2
import numpy as np

from armsight.apps.base import AppContext, AppSpec, Window
from armsight.apps.color_threshold import Settings
from armsight.apps.sightings import Sightings
from armsight.apps.vision_app import VisionApp
from armsight.config.catalogue import default_catalogue
from armsight.graph import Graph
from armsight.graph import names as N
from armsight.graph.messages import Header, ObjectInfo, ObjectsInfo
from armsight.vision.color_detect import detect_color


class ColorRecognition(VisionApp):
    video_window = "result_image"
    WINDOWS = (Window("BGR"), Window("result_image", N.RESULT_IMAGE))

    def __init__(self, graph: Graph, ctx: AppContext, s: Settings) -> None:
        super().__init__(graph, ctx, "color_detection")
        self.s = s
        self.found = 0
        self.last: dict[str, Any] | None = None
        self._objects_pub = self.create_publisher(ObjectsInfo, "~/objects")
        self.sightings = Sightings({s.color: s.lab_range}, s.unseen_warning)

    def use_lab_config(self, lab: Any) -> bool:
        self.s = replace(self.s, lab_range=lab.get(self.s.color))
        return True

    def on_image(self, bgr: np.ndarray, info: Any, stamp: float) -> None:
        result = detect_color(bgr, self.s.lab_range)
        out = bgr.copy()
        header = Header.at(stamp, "depth_cam_color_frame")
        objects: list[ObjectInfo] = []
        blob = result.blob
        self.sightings.note(self.get_clock().now(), [self.s.color] if blob is not None else [], self.get_logger())
        if blob is not None:
            self.found += 1
            cat = default_catalogue()  # a lab colour the catalogue knows is drawn in its colour
            colour = cat[self.s.color].draw_bgr if self.s.color in cat else (0, 255, 255)
            cv2.drawContours(out, [np.intp(blob.corners)], -1, colour, 2)
            cv2.circle(out, blob.center_int, 4, colour, -1)
            x, y = blob.center
            objects = [ObjectInfo(label=self.s.color, kind="color", center_x=float(x), center_y=float(y),
                                  width=float(blob.size[0]), height=float(blob.size[1]), angle=float(blob.yaw_deg),
                                  corners=np.asarray(blob.corners, dtype=np.float64).reshape(-1), score=1.0)]
            self.last = {"color": self.s.color, "x": round(x, 1), "y": round(y, 1), "area": round(blob.area, 1)}
            if self.found == 1 or self.found % 30 == 0:
                self.report(f"{self.s.color}: centre ({x:.1f}, {y:.1f}) px, area {blob.area:.0f}", **self.last)
        self.show("BGR", bgr, stamp, header.frame_id)
        self.show("result_image", out, stamp, header.frame_id)
        self._objects_pub.publish(ObjectsInfo(header, objects))

    def summary(self) -> dict[str, Any]:
        return {"app": "color_recognition", "color": self.s.color, "frames": self.frames,
                "frames_found": self.found, "last": self.last}


SPEC = AppSpec(name="color_recognition", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: ColorRecognition(g, ctx, s), settings_type=Settings, needs_arm=False,
               default_duration=2.0)
