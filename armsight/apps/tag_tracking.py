"""tag_tracking: keep an AprilTag (tag36h11) at the image centre.

The predictive tracker by default (:mod:`armsight.control.tracking`); ``--controller course`` runs the
course's loops: base P = 0.092 pulses per pixel of x error, reach P = 0.00008 m per pixel of y error, each
frame. Either way the base pulse stays inside 200..800 (:mod:`armsight.control.pid`). The tag's centre is the
intersection of its quad's diagonals (the exact projection of its centre).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

import numpy as np

from armsight.apps._tracking import TUNED_GAINS, LastSighting, Target, TrackingApp, TrackingFlags
from armsight.apps.base import AppContext, AppSpec, MovingTarget
from armsight.apps.flags import derived, flag
from armsight.control.pid import TAG_TRACKING_GAINS
from armsight.control.tracking import TrackerSettings
from armsight.graph import Graph
from armsight.vision.apriltags import TagDetector

# Around the last sighting, search only a window this many times the tag's size (the whole image when lost).
SEARCH_MARGIN = 3.0


@dataclass(frozen=True)
class TagTrackingSettings(TrackingFlags):
    tag_id: int = flag(1, "the tag36h11 id to follow",
                       check=lambda v: None if 0 <= v <= 586 else "tag36h11 ids are 0..586")
    # The tag's centre is exact to a fraction of a pixel: a short fit window follows the curve closely.
    tracker: TrackerSettings = derived(TrackerSettings(gains=TAG_TRACKING_GAINS, feedback=TUNED_GAINS,
                                                       fit_window_s=0.4))


class TagTracking(TrackingApp):
    def __init__(self, graph: Graph, ctx: AppContext, settings: TagTrackingSettings) -> None:
        super().__init__(graph, ctx, "tag_tracking", settings.tracker_settings(settings.tracker))
        self.settings = settings
        self.detector = TagDetector(ids={settings.tag_id})
        self.last = LastSighting(SEARCH_MARGIN)

    def find(self, bgr: np.ndarray, stamp: float) -> Target | None:
        def detect(window: tuple[int, int, int, int] | None) -> Target | None:
            found = self.detector.detect(bgr, roi=window)
            return Target(center=found[0].center, corners=found[0].corners, label=found[0].label) if found else None

        target = self.last.search(bgr.shape, detect)
        if target is not None:
            self.last.points = target.corners
        return target


def _scenario(args: argparse.Namespace) -> dict[str, Any]:
    tag = getattr(args, "tag_id", 1)
    return {"blocks": 0, "labels": [], "moving_target": f"tag{tag}" if tag in (1, 2, 3) else "tag1"}


def _create(graph: Graph, ctx: AppContext, settings: Any) -> TagTracking:
    return TagTracking(graph, ctx, settings or TagTrackingSettings())


SPEC = AppSpec(name="tag_tracking", summary=__doc__.splitlines()[0].split(": ", 1)[1], create=_create,
               settings_type=TagTrackingSettings, default_duration=20.0,
               scenario=_scenario, moving_target=MovingTarget("table"))
