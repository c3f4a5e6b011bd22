"""The shape of the apps that look at the table from the observation pose: a :class:`TableView` built from
the first frame's camera info (and the read-back pulses, for the kinematics mapping), then ``on_table``."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from armsight.apps.base import AppContext
from armsight.apps.sightings import Sightings
from armsight.apps.table_view import TableConfig, TableView, draw_objects
from armsight.apps.vision_app import VisionApp
from armsight.graph import Graph
from armsight.vision.table_objects import TableObject


class TableApp(VisionApp):
    report_every = 30  # frames between printed coordinate lines (the first frame always prints)

    def __init__(self, graph: Graph, ctx: AppContext, name: str, table: TableConfig,
                 unseen_warning: float = 10.0) -> None:
        super().__init__(graph, ctx, name)
        self.table = table
        self.unseen_warning = unseen_warning
        self.view: TableView | None = None
        self.sightings = Sightings({}, unseen_warning)
        self.last_objects: list[TableObject] = []

    def on_image(self, bgr: np.ndarray, info: Any, stamp: float) -> None:
        if info is None:
            return
        if self.view is None:
            self.view = TableView(self.table, info, self.arm_pulses(), self.profile)
            self.sightings = colour_sightings(self.table, self.view.labels, self.unseen_warning)
        objects = self.view.detect(bgr)
        self.sightings.note(self.get_clock().now(), [o.label for o in objects], self.get_logger())
        self.last_objects = objects
        self.on_table(bgr, objects, stamp, self.frames == 1 or self.frames % self.report_every == 0)

    def use_lab_config(self, lab: Any) -> bool:
        self.table = replace(self.table, lab=lab)
        self.view = None  # rebuilt with the new ranges at the next frame
        return True

    def on_table(self, bgr: np.ndarray, objects: list[TableObject], stamp: float, print_now: bool) -> None:
        raise NotImplementedError

    def draw(self, bgr: np.ndarray, objects: list[TableObject], text: dict[int, str] | None = None) -> np.ndarray:
        return draw_objects(bgr, objects, text)


def colour_sightings(table: TableConfig, labels: tuple[str, ...], after_s: float) -> Sightings:
    """The colour labels among ``labels``, with their ranges, to report when never seen."""
    cat = table.cat
    return Sightings({label: cat.lab_range(label) for label in labels if label in cat.color_labels}, after_s)
