"""The shape of the apps that look at the table from the observation pose: a :class:`TableView` built from
the first frame's camera info (and the read-back pulses, for the kinematics mapping), then ``on_table``."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from armsight.apps.base import AppContext
from armsight.apps.table_view import TableConfig, TableView
from armsight.apps.vision_app import VisionApp
from armsight.graph import Graph
from armsight.graph.messages import ObjectInfo

DRAW_BGR = {"red": (0, 0, 255), "green": (0, 200, 0), "blue": (255, 0, 0)}


class TableApp(VisionApp):
    report_every = 30  # frames between printed coordinate lines (the first frame always prints)

    def __init__(self, graph: Graph, ctx: AppContext, name: str, table: TableConfig) -> None:
        super().__init__(graph, ctx, name)
        self.table = table
        self.view: TableView | None = None
        self.last_objects: list[ObjectInfo] = []

    def on_image(self, bgr: np.ndarray, info: Any, stamp: float) -> None:
        if info is None:
            return
        if self.view is None:
            self.view = TableView(self.table, info, self.arm_pulses(), self.profile)
        objects = self.view.detect(bgr)
        self.last_objects = objects
        self.on_table(bgr, objects, stamp, self.frames == 1 or self.frames % self.report_every == 0)

    def on_table(self, bgr: np.ndarray, objects: list[ObjectInfo], stamp: float, print_now: bool) -> None:
        raise NotImplementedError

    def draw(self, bgr: np.ndarray, objects: list[ObjectInfo], text: dict[int, str] | None = None) -> np.ndarray:
        out = bgr.copy()
        for i, o in enumerate(objects):
            colour = DRAW_BGR.get(o.label, (255, 0, 255))
            pts = np.asarray(o.corners_px, dtype=np.int32).reshape(-1, 1, 2)
            cv2.polylines(out, [pts], True, colour, 2)
            cx, cy = int(round(o.center_px[0])), int(round(o.center_px[1]))
            cv2.circle(out, (cx, cy), 3, colour, -1)
            label = text.get(i, o.label) if text else o.label
            cv2.putText(out, label, (cx - 30, cy - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv2.LINE_AA)
        return out
