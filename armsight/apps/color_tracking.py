"""color_tracking: keep a coloured block at the image centre (base from the x error, reach through IK from y).

As the course does: each frame the colour's LAB mask (``lab_config.yaml``), its largest blob above an area
threshold, and the blob's centre against the image centre; the x error turns the base (servo 1) and the y
error moves the arm through ``/kinematics/set_pose_target`` (:mod:`armsight.control.tracking`), by the
predictive tracker unless ``--controller course``. The blob's centre is that of the whole visible block,
top and sides, a few pixels from its top face's centre in a tilted view.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace
from typing import Any, Self

import numpy as np

from armsight.apps import flags
from armsight.apps._tracking import TUNED_GAINS, LastSighting, Target, TrackingApp, TrackingFlags
from armsight.apps.base import AppContext, AppSpec, MovingTarget
from armsight.config.catalogue import catalogue_for
from armsight.config.lab_config import LabRange, load_lab_config
from armsight.control.pid import TAG_TRACKING_GAINS
from armsight.control.tracking import TrackerSettings
from armsight.graph import Graph
from armsight.vision.color_detect import detect_color

# Blobs smaller than this (px^2 at 640x480) are noise, not the block.
MIN_AREA = 300.0
# Around the last sighting, look first in a window this many times the blob's size (LastSighting).
SEARCH_MARGIN = 3.0


@dataclass(frozen=True)
class ColorTrackingSettings(flags.LabFlags, TrackingFlags):
    color: str = flags.flag("red", "colour of lab_config.yaml (default red)")
    lab_range: LabRange | None = flags.derived()  # the colour's range (resolve); None: the vendor's
    min_area: float = flags.flag(MIN_AREA, "smallest blob area, px^2", check=flags.at_least(0, "must be >= 0"))
    # The course gives no gains for colour tracking of its own; the tag tracker's carry over (same loops), and
    # so do the tag tracker's tuned ones (the blob's centre is as steady as a tag's, to a pixel).
    tracker: TrackerSettings = flags.derived(TrackerSettings(gains=TAG_TRACKING_GAINS, feedback=TUNED_GAINS,
                                                             fit_window_s=0.4))

    def resolve(self, ctx: flags.FlagContext) -> Self:
        return replace(self, lab_range=self.colour_range(ctx, self.color))


class ColorTracking(TrackingApp):
    def __init__(self, graph: Graph, ctx: AppContext, settings: ColorTrackingSettings) -> None:
        super().__init__(graph, ctx, "color_tracking", settings.tracker_settings(settings.tracker))
        self.settings = settings
        self.lab_range = settings.lab_range or load_lab_config().get(settings.color)
        self.last = LastSighting(SEARCH_MARGIN)

    def use_lab_config(self, lab: Any) -> bool:
        self.lab_range = lab.get(self.settings.color)
        return True

    def find(self, bgr: np.ndarray, stamp: float) -> Target | None:
        def detect(window: tuple[int, int, int, int] | None) -> Target | None:
            x, y, w, h = window or (0, 0, bgr.shape[1], bgr.shape[0])
            blob = detect_color(bgr[y:y + h, x:x + w], self.lab_range, min_area=self.settings.min_area).blob
            if blob is None:
                return None
            return Target(center=(blob.center[0] + x, blob.center[1] + y), corners=blob.corners + (x, y),
                          label=self.settings.color)

        target = self.last.search(bgr.shape, detect)
        if target is not None:
            self.last.points = target.corners
        return target


def _scenario(args: argparse.Namespace) -> dict[str, Any]:
    color = getattr(args, "color", "red")
    cat = catalogue_for(getattr(args, "config_dir", None))
    target = color if color in cat.color_labels else cat.color_labels[0]  # a lab colour that is no block: the first
    return {"blocks": 0, "labels": [], "moving_target": target, "catalogue": cat}


def _create(graph: Graph, ctx: AppContext, settings: Any) -> ColorTracking:
    return ColorTracking(graph, ctx, settings or ColorTrackingSettings())


SPEC = AppSpec(name="color_tracking", summary=__doc__.splitlines()[0].split(": ", 1)[1], create=_create,
               settings_type=ColorTrackingSettings, default_duration=20.0,
               scenario=_scenario, moving_target=MovingTarget("table"))
