"""coordinate_transform: each block from pixel to camera frame to world frame, with the transform printed."""

from __future__ import annotations

from typing import Any

import numpy as np

from armsight.apps.base import AppSpec, Window
from armsight.apps.table_app import TableApp
from armsight.apps.table_view import TableFlags
from armsight.geometry.transforms import invert_T, transform_points
from armsight.vision.table_objects import TableObject


class CoordinateTransform(TableApp):
    video_window = "result_image"
    WINDOWS = (Window("BGR"), Window("result_image"))

    def _chain(self, o: TableObject) -> dict[str, Any]:
        assert self.view is not None
        p_world = np.asarray(o.position, dtype=float) + [0.0, 0.0, 0.015]  # the top face's centre
        p_cam = transform_points(invert_T(self.view.T_world_cam), p_world)
        return {"label": o.label, "pixel": [round(v, 2) for v in o.center_px],
                "camera": [round(float(v), 4) for v in p_cam], "world": [round(float(v), 4) for v in p_world]}

    def on_table(self, bgr: np.ndarray, objects: list[TableObject], stamp: float, print_now: bool) -> None:
        chains = [self._chain(o) for o in objects]
        text = {i: f"{c['label']} w({c['world'][0]:.3f}, {c['world'][1]:.3f})" for i, c in enumerate(chains)}
        self.show("BGR", bgr)
        self.show("result_image", self.draw(bgr, objects, text))
        if self.frames == 1:
            T = self.view.T_world_cam
            rows = "; ".join(" ".join(f"{v:+.4f}" for v in r) for r in T[:3])
            self.report(f"T_world_cam: [{rows}]", T_world_cam=np.round(T, 6).tolist())
        if print_now:
            for c in chains:
                self.report(f"{c['label']}: pixel {tuple(c['pixel'])} -> camera {tuple(c['camera'])} m "
                            f"-> world {tuple(c['world'])} m", **c)
        self.chains = chains

    def summary(self) -> dict[str, Any]:
        return {"app": "coordinate_transform", "frames": self.frames, "objects": getattr(self, "chains", [])}


SPEC = AppSpec(name="coordinate_transform", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: CoordinateTransform(g, ctx, "coordinate_transform", s.table, s.unseen_warning),
               settings_type=TableFlags, needs_arm=False, default_duration=2.0)
