"""pixel_coordinate: the pixel coordinates of every block's centre in the work area, drawn and printed."""

from __future__ import annotations

from typing import Any

import numpy as np

from armsight.apps.base import AppSpec, Window
from armsight.apps.table_app import TableApp
from armsight.apps.table_view import TableFlags
from armsight.vision.table_objects import TableObject


class PixelCoordinate(TableApp):
    video_window = "result_image"
    WINDOWS = (Window("BGR"), Window("result_image"))

    def on_table(self, bgr: np.ndarray, objects: list[TableObject], stamp: float, print_now: bool) -> None:
        text = {i: f"{o.label} ({o.center_px[0]:.0f}, {o.center_px[1]:.0f})" for i, o in enumerate(objects)}
        self.show("BGR", bgr)
        self.show("result_image", self.draw(bgr, objects, text))
        if print_now:
            for o in objects:
                x, y = o.center_px
                self.report(f"{o.label}: pixel ({x:.1f}, {y:.1f})", label=o.label, u=round(x, 2), v=round(y, 2))

    def summary(self) -> dict[str, Any]:
        return {"app": "pixel_coordinate", "frames": self.frames,
                "objects": [{"label": o.label, "u": round(o.center_px[0], 2), "v": round(o.center_px[1], 2)}
                            for o in self.last_objects]}


SPEC = AppSpec(name="pixel_coordinate", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: PixelCoordinate(g, ctx, "pixel_coordinate", s.table, s.unseen_warning),
               settings_type=TableFlags, needs_arm=False, default_duration=2.0)
