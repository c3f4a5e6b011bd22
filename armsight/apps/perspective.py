"""perspective: the work area seen from straight above (a four-point perspective transform), with a cm grid."""

from __future__ import annotations

from typing import Any

import numpy as np

from armsight.apps.base import AppSpec, Window
from armsight.apps.table_app import TableApp
from armsight.apps.table_view import TableFlags
from armsight.geometry.perspective import birds_eye_view
from armsight.geometry.table_mapping import TableMapping
from armsight.vision.table_objects import TableObject


class Perspective(TableApp):
    video_window = "perspective"
    WINDOWS = (Window("BGR"), Window("perspective"))

    def on_table(self, bgr: np.ndarray, objects: list[TableObject], stamp: float, print_now: bool) -> None:
        assert self.view is not None
        mapping = TableMapping(self.view.camera, self.view.T_world_cam)
        top = birds_eye_view(bgr, mapping, height=0.0, px_per_m=2500.0)
        self.shape = top.image.shape
        self.show("BGR", bgr)
        self.show("perspective", top.image)
        if print_now:
            h, w = top.image.shape[:2]
            self.report(f"top view {w}x{h} px at {top.px_per_m:.0f} px/m", width=w, height=h,
                        px_per_m=top.px_per_m)

    def summary(self) -> dict[str, Any]:
        shape = getattr(self, "shape", None)
        return {"app": "perspective", "frames": self.frames, "size": list(shape[1::-1]) if shape else None}


SPEC = AppSpec(name="perspective", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: Perspective(g, ctx, "perspective", s.table, s.unseen_warning),
               settings_type=TableFlags, needs_arm=False, default_duration=2.0)
