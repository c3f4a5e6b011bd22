"""The apps that read LAB thresholds go on with new ones at once (the dashboard's tuner saved them); the others
say they read none."""

from __future__ import annotations

import numpy as np

from armsight.apps.base import AppContext
from armsight.apps.camera_view import SPEC as CAMERA_VIEW
from armsight.apps.color_threshold import ColorThreshold, Settings
from armsight.apps.color_tracking import ColorTracking, ColorTrackingSettings
from armsight.config.lab_config import load_lab_config
from armsight.graph import Graph, ManualClock
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")
VENDOR = load_lab_config()
# red with L at most 10: nothing lit passes
DARK_RED = load_lab_config().with_range(type(VENDOR["red"])("red", (0, 146, 146), (10, 187, 207)))


def red_patch() -> np.ndarray:
    img = np.full((120, 160, 3), (200, 200, 200), np.uint8)
    img[30:90, 50:110] = (60, 60, 170)  # BGR red, LAB (106, 173, 153): inside the vendor's red
    return img


def test_color_threshold_masks_with_the_new_range_from_the_next_frame():
    app = ColorThreshold(Graph(ManualClock()), AppContext(profile=JETARM), Settings(lab_range=VENDOR["red"]))
    app.on_image(red_patch(), None, 0.0)
    assert app.mask_fraction > 0.1
    assert app.use_lab_config(DARK_RED) is True
    app.on_image(red_patch(), None, 0.1)
    assert app.mask_fraction == 0.0
    assert app.summary()["lab_max"] == [10, 187, 207]


def test_color_tracking_looks_for_the_new_range():
    app = ColorTracking(Graph(ManualClock()), AppContext(profile=JETARM),
                        ColorTrackingSettings(lab_range=VENDOR["red"], min_area=100.0))
    assert app.find(red_patch(), 0.0) is not None
    assert app.use_lab_config(DARK_RED) is True
    assert app.find(red_patch(), 0.1) is None


def test_an_app_without_thresholds_says_it_reads_none():
    app = CAMERA_VIEW.create(Graph(ManualClock()), AppContext(profile=JETARM), None)
    assert app.use_lab_config(DARK_RED) is False
