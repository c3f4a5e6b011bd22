"""face_tracking: keep a face at the image centre, found with OpenCV's shipped Haar cascade.

``haarcascade_frontalface_default.xml`` from ``cv2.data.haarcascades`` (shipped inside opencv-python, never
downloaded), run on a half-size grey frame for speed; the largest face is followed by the predictive tracker
(:mod:`armsight.control.tracking`), its y loop tilting the tool, or with ``--controller course`` by the
course's loops with the tag tracker's gains, the y loop moving the tool's height inside 0.23..0.30 m (a face
moving by more than that is out of their reach). Under the simulator the carrier holds scikit-image's
astronaut photo; the face box's centre sits about 10 px from the photo's centre.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from armsight.apps._tracking import LastSighting, Target, TrackingApp, TrackingFlags
from armsight.apps.base import AppContext, AppSpec, MovingTarget
from armsight.apps.flags import at_least, derived, flag
from armsight.control.pid import TAG_TRACKING_GAINS
from armsight.control.tracking import TrackerSettings
from armsight.errors import DeviceError
from armsight.graph import Graph

CASCADE = "haarcascade_frontalface_default.xml"
SCALE = 0.5
# Around the last face, look first in a window this many times its size (LastSighting).
SEARCH_MARGIN = 2.0
# The cascade's steps: between scales, and the overlapping detections a face needs; the retry's (a face
# seen on the last frame and missed on this one) are finer and fewer.
SCALE_FACTOR, MIN_NEIGHBORS = 1.15, 4
RETRY_SCALE_FACTOR, RETRY_MIN_NEIGHBORS = 1.05, 3
# The face stands upright in front of the arm, so (as in the course) the camera looks forward: the tool at
# about (0.13, 0, 0.25) m, tilted 22 degrees down, looking at a point 0.3 m ahead at 0.22 m height. The y
# loop moves the tool's height, inside the course's 0.23..0.30 m.
FACE_START_PULSES = (500, 676, 204, 154, 500)
# How far ahead of the camera the face is expected (the image Jacobian's point; a tilt barely depends on it).
FACE_DISTANCE_M = 0.3


def load_cascade(name: str = CASCADE) -> cv2.CascadeClassifier:
    path = Path(cv2.data.haarcascades) / name
    cascade = cv2.CascadeClassifier(str(path))
    if cascade.empty():
        raise DeviceError(f"OpenCV's Haar cascade {path} is missing or unreadable")
    return cascade


@dataclass(frozen=True)
class FaceTrackingSettings(TrackingFlags):
    scale: float = derived(SCALE)
    min_face_px: int = flag(40, "smallest face side, pixels (at full resolution)", name="--min-face",
                            check=at_least(8, "must be >= 8"))
    # The face moves by more than the course's height range: the y loop tilts the tool (the course's moves
    # the height, with --controller course).
    # The predictive tracker's feedback and fit window, tuned on eval tracking (circle, 5 cm/s; the cascade's
    # box jitters by about a pixel): a 0.6 s window.
    tracker: TrackerSettings = derived(TrackerSettings(gains=TAG_TRACKING_GAINS, y_axis="pitch",
                                                       course_y_axis="height", fit_window_s=0.6,
                                                       target_depth_m=FACE_DISTANCE_M))


class FaceTracking(TrackingApp):
    start_pulses = FACE_START_PULSES
    on_table = False

    def __init__(self, graph: Graph, ctx: AppContext, settings: FaceTrackingSettings) -> None:
        super().__init__(graph, ctx, "face_tracking", settings.tracker_settings(settings.tracker))
        self.settings = settings
        self.cascade = load_cascade()
        self.last = LastSighting(SEARCH_MARGIN)  # at the detection scale

    def find(self, bgr: np.ndarray, stamp: float) -> Target | None:
        s = self.settings.scale
        gray = cv2.cvtColor(cv2.resize(bgr, None, fx=s, fy=s, interpolation=cv2.INTER_AREA), cv2.COLOR_BGR2GRAY)
        min_side = max(8, int(self.settings.min_face_px * s))

        def detect(window: tuple[int, int, int, int] | None) -> tuple[float, ...] | None:
            x, y, w, h = window or (0, 0, gray.shape[1], gray.shape[0])
            m = min_side
            if window is not None and self.last.points is not None:
                # a face seen a frame ago has about the same size: skip the scales far below it
                m = max(m, int(0.7 * float(np.ptp(self.last.points, axis=0).min())))
            faces = self.cascade.detectMultiScale(gray[y:y + h, x:x + w], scaleFactor=SCALE_FACTOR,
                                                  minNeighbors=MIN_NEIGHBORS, minSize=(m, m))
            if len(faces) == 0:
                return None
            fx, fy, fw, fh = max(faces, key=lambda f: f[2] * f[3])
            return float(fx + x), float(fy + y), float(fw), float(fh)

        face = self.last.search(gray.shape, detect)
        if face is None and self.seen:
            # A face seen a frame ago is still there far more often than not: before calling it lost, look
            # once more with finer scale steps and fewer neighbours (the cascade misses a scale now and then).
            faces = self.cascade.detectMultiScale(gray, scaleFactor=RETRY_SCALE_FACTOR,
                                                  minNeighbors=RETRY_MIN_NEIGHBORS, minSize=(min_side, min_side))
            if len(faces):
                fx, fy, fw, fh = max(faces, key=lambda f: f[2] * f[3])
                face = float(fx), float(fy), float(fw), float(fh)
        if face is None:
            return None
        fx, fy, fw, fh = face
        self.last.points = np.array([[fx, fy], [fx + fw, fy + fh]])
        x, y, w, h = (v / s for v in face)
        return Target(center=(x + w / 2, y + h / 2), box=(x, y, w, h), label="face")


def _scenario(args: argparse.Namespace) -> dict[str, Any]:
    return {"blocks": 0, "labels": [], "moving_target": "face"}


def _create(graph: Graph, ctx: AppContext, settings: Any) -> FaceTracking:
    return FaceTracking(graph, ctx, settings or FaceTrackingSettings())


SPEC = AppSpec(name="face_tracking", summary=__doc__.splitlines()[0].split(": ", 1)[1], create=_create,
               settings_type=FaceTrackingSettings, default_duration=20.0,
               scenario=_scenario, moving_target=MovingTarget("upright", start_pulses=FACE_START_PULSES))
