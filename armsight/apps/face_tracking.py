"""face_tracking: keep a face at the image centre, found with OpenCV's shipped Haar cascade.

``haarcascade_frontalface_default.xml`` from ``cv2.data.haarcascades`` (shipped inside opencv-python, never
downloaded), run on a half-size grey frame for speed; the largest face is followed with the tag tracker's
gains. Under the simulator the carrier holds scikit-image's astronaut photo.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from armsight.apps._tracking import Target, TrackingApp, search_window
from armsight.apps.base import AppContext, AppSpec
from armsight.control.pid import TAG_TRACKING_GAINS
from armsight.control.tracking import TrackerSettings
from armsight.errors import ConfigError, DeviceError
from armsight.graph import Graph

CASCADE = "haarcascade_frontalface_default.xml"
SCALE = 0.5
# Around the last face, look first in a window this many times its size (the whole frame when it is not there).
SEARCH_MARGIN = 2.0
# The face stands upright in front of the arm, so (as in the course) the camera looks forward: the tool at
# about (0.13, 0, 0.25) m, tilted 22 degrees down, looking at a point 0.3 m ahead at 0.22 m height. The y
# loop moves the tool's height, inside the course's 0.23..0.30 m.
FACE_START_PULSES = (500, 676, 204, 154, 500)


def load_cascade(name: str = CASCADE) -> cv2.CascadeClassifier:
    path = Path(cv2.data.haarcascades) / name
    cascade = cv2.CascadeClassifier(str(path))
    if cascade.empty():
        raise DeviceError(f"OpenCV's Haar cascade {path} is missing or unreadable")
    return cascade


@dataclass(frozen=True)
class FaceTrackingSettings:
    scale: float = SCALE
    min_face_px: int = 40  # at full resolution
    tracker: TrackerSettings = TrackerSettings(gains=TAG_TRACKING_GAINS, y_axis="height")


class FaceTracking(TrackingApp):
    start_pulses = FACE_START_PULSES

    def __init__(self, graph: Graph, ctx: AppContext, settings: FaceTrackingSettings) -> None:
        super().__init__(graph, ctx, "face_tracking", settings.tracker)
        self.settings = settings
        self.cascade = load_cascade()
        self._last: np.ndarray | None = None  # corners of the last face, at the detection scale

    def _faces(self, gray: np.ndarray, offset: tuple[int, int] = (0, 0), min_side: int = 0
               ) -> list[tuple[float, ...]]:
        m = max(8, int(self.settings.min_face_px * self.settings.scale), min_side)
        faces = self.cascade.detectMultiScale(gray, scaleFactor=1.15, minNeighbors=4, minSize=(m, m))
        return [(x + offset[0], y + offset[1], w, h) for x, y, w, h in faces]

    def find(self, bgr: np.ndarray, stamp: float) -> Target | None:
        s = self.settings.scale
        gray = cv2.cvtColor(cv2.resize(bgr, None, fx=s, fy=s, interpolation=cv2.INTER_AREA), cv2.COLOR_BGR2GRAY)
        faces = []
        if self._last is not None:
            window = search_window(self._last, gray.shape, SEARCH_MARGIN)
            if window is not None:
                x, y, w, h = window
                # a face seen a frame ago has about the same size: skip the scales far below it
                side = int(0.7 * float((self._last[1] - self._last[0]).min()))
                faces = self._faces(gray[y:y + h, x:x + w], (x, y), side)
        if not faces:
            faces = self._faces(gray)
        if not faces:
            self._last = None
            return None
        fx, fy, fw, fh = max(faces, key=lambda f: f[2] * f[3])
        self._last = np.array([[fx, fy], [fx + fw, fy + fh]], dtype=float)
        x, y, w, h = (float(v) / s for v in (fx, fy, fw, fh))
        return Target(center=(x + w / 2, y + h / 2), box=(x, y, w, h), label="face")


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--min-face", type=int, default=40, help="smallest face side, pixels")


def _settings(args: argparse.Namespace) -> FaceTrackingSettings:
    if args.min_face < 8:
        raise ConfigError("must be >= 8", key="--min-face", value=args.min_face)
    return FaceTrackingSettings(min_face_px=args.min_face)


def _scenario(args: argparse.Namespace) -> dict[str, Any]:
    return {"blocks": 0, "labels": [], "moving_target": "face"}


def _create(graph: Graph, ctx: AppContext, settings: Any) -> FaceTracking:
    return FaceTracking(graph, ctx, settings or FaceTrackingSettings())


SPEC = AppSpec(name="face_tracking", summary=__doc__.splitlines()[0].split(": ", 1)[1], create=_create,
               add_arguments=_add_arguments, settings=_settings, default_duration=20.0, scenario=_scenario)
