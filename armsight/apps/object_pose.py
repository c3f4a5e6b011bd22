"""object_pose: every block's position on the table (metres, world frame) and yaw, drawn and printed."""

from __future__ import annotations

from typing import Any

import numpy as np

from armsight.apps.base import AppSpec, Window
from armsight.apps.table_app import TableApp
from armsight.apps.table_view import TableFlags
from armsight.vision.table_objects import TableObject


def _pose(o: TableObject) -> dict[str, Any]:
    x, y, z = o.position or (float("nan"),) * 3
    return {"label": o.label, "x": round(x, 4), "y": round(y, 4), "z": round(z, 4), "yaw": round(o.yaw_deg or 0.0, 1)}


class ObjectPose(TableApp):
    video_window = "result_image"
    WINDOWS = (Window("BGR"), Window("result_image"))

    def on_table(self, bgr: np.ndarray, objects: list[TableObject], stamp: float, print_now: bool) -> None:
        text = {}
        for i, o in enumerate(objects):
            p = _pose(o)
            text[i] = f"{o.label} ({p['x'] * 100:.1f}, {p['y'] * 100:.1f}) cm {p['yaw']:.0f} deg"
        self.show("BGR", bgr)
        self.show("result_image", self.draw(bgr, objects, text))
        if print_now:
            for o in objects:
                p = _pose(o)
                self.report(f"{o.label}: x {p['x']:.4f} y {p['y']:.4f} z {p['z']:.4f} m, yaw {p['yaw']:.1f} deg", **p)

    def summary(self) -> dict[str, Any]:
        return {"app": "object_pose", "frames": self.frames, "objects": [_pose(o) for o in self.last_objects]}


SPEC = AppSpec(name="object_pose", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: ObjectPose(g, ctx, "object_pose", s.table, s.unseen_warning),
               settings_type=TableFlags, needs_arm=False, default_duration=2.0)
