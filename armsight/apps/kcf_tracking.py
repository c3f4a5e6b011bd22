"""kcf_tracking: follow whatever is in --roi X,Y,W,H with a KCF tracker, noticing loss and re-selecting.

As the course does: OpenCV's KCF tracker (``cv2.TrackerKCF_create``) runs on the frame scaled to a quarter
of its resolution (half of each side), initialised from the chosen region, and the box's centre is kept at
the image centre by the predictive tracker (:mod:`armsight.control.tracking`), or with ``--controller course``
with the course's KCF gains (base P = 0.05, reach P = 0.00006). Loss is noticed when KCF
says so or when its box leaves the image or changes size implausibly; the target is then re-selected by
searching the frame for the region's first appearance (normalised cross-correlation) and KCF starts again
there, or, for a target with a colour of its own, for the largest region of the region's hue and saturation
(a histogram back-projection, which neither rotation nor a new background fools). The same colour model
checks KCF every few frames: a box that no longer holds the target's colour has drifted and counts as lost.
``~/set_roi`` (a string "X,Y,W,H") re-selects by hand, as the course's mouse selection does.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from armsight.apps._tracking import TUNED_GAINS, Target, TrackingApp, TrackingFlags
from armsight.apps.base import AppContext, AppSpec, MovingTarget
from armsight.apps.flags import derived, flag
from armsight.control.pid import KCF_TRACKING_GAINS
from armsight.control.tracking import TrackerSettings
from armsight.errors import ConfigError
from armsight.graph import Graph
from armsight.graph.messages import SetStringList

SCALE = 0.5  # per side: a quarter of the pixels
# Re-selection accepts a match at least this good (normalised cross-correlation, -1..1).
RESELECT_SCORE = 0.6
# A box that grows or shrinks by more than this factor against the chosen one counts as lost.
MAX_SIZE_CHANGE = 2.0
# While KCF holds the target, its latest look is remembered every this many frames (for re-selection), as
# long as it still resembles the chosen region at least this well.
REFRESH_FRAMES = 10
REFRESH_SCORE = 0.5
# The colour model: hue x saturation histogram of the region's inner part, over pixels with some colour.
HIST_BINS = (30, 32)
MIN_SATURATION, MIN_VALUE = 50, 40
INNER = 0.6  # the central fraction of the region (per side) that holds the target, not its background
MIN_COLOURED = 0.3  # the model exists only when this much of the inner part is coloured
DRIFT_RATIO = 0.35  # a box whose colour match falls below this fraction of the first one has drifted


def parse_roi(text: str) -> tuple[int, int, int, int]:
    try:
        x, y, w, h = (int(round(float(v))) for v in str(text).split(","))
    except ValueError:
        raise ConfigError("expected X,Y,W,H (four integers, pixels)", key="--roi", value=text) from None
    if w < 8 or h < 8 or x < 0 or y < 0:
        raise ConfigError("the region must be at least 8x8 px and start inside the image", key="--roi",
                          value=text)
    return x, y, w, h


@dataclass(frozen=True)
class KcfTrackingSettings(TrackingFlags):
    roi: tuple[int, int, int, int] = flag((280, 200, 80, 80), "X,Y,W,H of the target in the first frame, pixels",
                                          parse=parse_roi)
    # Only the simulated scene reads it (the app follows whatever is in --roi).
    target: str = flag("red", "under the simulator: what rides the carrier")
    scale: float = derived(SCALE)
    reselect_score: float = derived(RESELECT_SCORE)
    # KCF's box wanders by a few pixels from frame to frame: the predictive tracker fits the target's track
    # over a longer window than for a tag (tuned on eval tracking, circle, 5 cm/s: 0.6 s, 9.5 px rms vs 10.5).
    tracker: TrackerSettings = derived(TrackerSettings(gains=KCF_TRACKING_GAINS, feedback=TUNED_GAINS,
                                                       fit_window_s=0.6))


class KcfTracking(TrackingApp):
    def __init__(self, graph: Graph, ctx: AppContext, settings: KcfTrackingSettings) -> None:
        super().__init__(graph, ctx, "kcf_tracking", settings.tracker_settings(settings.tracker))
        self.settings = settings
        self.kcf: Any = None
        self.template: np.ndarray | None = None  # the chosen region's look, at the tracker's scale
        self.recent: np.ndarray | None = None  # its latest look while tracked (same size)
        self._since_refresh = 0
        self.size0: tuple[float, float] | None = None
        self.hist: np.ndarray | None = None  # the colour model (None: the target has no colour of its own)
        self.match0 = 0.0  # the colour match of the chosen region
        self.roi = settings.roi
        self.reselections = 0
        self.create_service(SetStringList, "~/set_roi", self._on_set_roi)

    def _on_set_roi(self, req: SetStringList.Request, resp: SetStringList.Response) -> SetStringList.Response:
        try:
            self.roi = parse_roi(",".join(req.data) if len(req.data) > 1 else (req.data or [""])[0])
        except ConfigError as exc:
            resp.success, resp.message = False, str(exc)
            return resp
        self.kcf = self.template = self.recent = self.hist = None
        resp.success = True
        return resp

    def _small(self, bgr: np.ndarray) -> np.ndarray:
        s = self.settings.scale
        return cv2.resize(bgr, None, fx=s, fy=s, interpolation=cv2.INTER_AREA) if s != 1.0 else bgr

    def _start(self, small: np.ndarray, box: tuple[int, int, int, int]) -> None:
        self.kcf = cv2.TrackerKCF_create()
        self.kcf.init(small, box)

    def _select(self, small: np.ndarray) -> tuple[int, int, int, int] | None:
        """The chosen region, scaled, clipped to the image; remembers its look for re-selection."""
        s = self.settings.scale
        x, y, w, h = (int(round(v * s)) for v in self.roi)
        H, W = small.shape[:2]
        x, y = min(max(0, x), W - 4), min(max(0, y), H - 4)
        w, h = min(w, W - x), min(h, H - y)
        if w < 4 or h < 4:
            return None
        self.template = small[y:y + h, x:x + w].copy()
        self.size0 = (float(w), float(h))
        self._colour_model(small, (x, y, w, h))
        return x, y, w, h

    @staticmethod
    def _inner(box: tuple[float, ...], shape: tuple[int, ...]) -> tuple[int, int, int, int]:
        x, y, w, h = box
        iw, ih = max(2, int(w * INNER)), max(2, int(h * INNER))
        x0 = int(round(x + (w - iw) / 2))
        y0 = int(round(y + (h - ih) / 2))
        x0, y0 = min(max(0, x0), shape[1] - 1), min(max(0, y0), shape[0] - 1)
        return x0, y0, min(iw, shape[1] - x0), min(ih, shape[0] - y0)

    @staticmethod
    def _hsv_mask(hsv: np.ndarray) -> np.ndarray:
        return cv2.inRange(hsv, (0, MIN_SATURATION, MIN_VALUE), (180, 255, 255))

    def _colour_model(self, small: np.ndarray, box: tuple[int, int, int, int]) -> None:
        x, y, w, h = self._inner(box, small.shape)
        hsv = cv2.cvtColor(small[y:y + h, x:x + w], cv2.COLOR_BGR2HSV)
        mask = self._hsv_mask(hsv)
        self.hist = None
        if cv2.countNonZero(mask) < MIN_COLOURED * w * h:
            return
        hist = cv2.calcHist([hsv], [0, 1], mask, list(HIST_BINS), [0, 180, 0, 256])
        self.hist = cv2.normalize(hist, None, 0, 255, cv2.NORM_MINMAX)
        self.match0 = self._colour_match(small, box)

    def _backproject(self, bgr: np.ndarray) -> np.ndarray:
        hsv = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
        prob = cv2.calcBackProject([hsv], [0, 1], self.hist, [0, 180, 0, 256], 1)
        return cv2.bitwise_and(prob, self._hsv_mask(hsv))

    def _colour_match(self, small: np.ndarray, box: tuple[float, ...]) -> float:
        x, y, w, h = self._inner(box, small.shape)
        return float(self._backproject(small[y:y + h, x:x + w]).mean()) if w > 0 and h > 0 else 0.0

    def _drifted(self, small: np.ndarray, box: tuple[float, ...]) -> bool:
        return self.hist is not None and self._colour_match(small, box) < DRIFT_RATIO * self.match0

    def _reselect(self, small: np.ndarray) -> tuple[int, int, int, int] | None:
        """Search the frame for the target's latest look, then for the chosen one."""
        for template in (self.recent, self.template):
            if template is None:
                continue
            th, tw = template.shape[:2]
            if th > small.shape[0] or tw > small.shape[1]:
                continue
            score = cv2.matchTemplate(small, template, cv2.TM_CCOEFF_NORMED)
            _, best, _, (x, y) = cv2.minMaxLoc(score)
            if best >= self.settings.reselect_score:
                return x, y, tw, th
        if self.hist is None or self.size0 is None:
            return None
        # the largest region of the target's colour, at least a third of the chosen region's inner part
        prob = self._backproject(small)
        _, fg = cv2.threshold(prob, 32, 255, cv2.THRESH_BINARY)
        fg = cv2.morphologyEx(fg, cv2.MORPH_OPEN, cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3)))
        n, _, stats, centroids = cv2.connectedComponentsWithStats(fg)
        if n <= 1:
            return None
        k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        w0, h0 = self.size0
        if stats[k, cv2.CC_STAT_AREA] < (w0 * INNER) * (h0 * INNER) / 3:
            return None
        cx, cy = centroids[k]
        H, W = small.shape[:2]
        x = min(max(0, int(round(cx - w0 / 2))), max(0, W - int(w0)))
        y = min(max(0, int(round(cy - h0 / 2))), max(0, H - int(h0)))
        return x, y, int(w0), int(h0)

    def _refresh(self, small: np.ndarray, box: tuple[float, ...]) -> None:
        self._since_refresh += 1
        if self.template is None or self._since_refresh < REFRESH_FRAMES:
            return
        self._since_refresh = 0
        th, tw = self.template.shape[:2]
        cx, cy = box[0] + box[2] / 2, box[1] + box[3] / 2
        x, y = int(round(cx - tw / 2)), int(round(cy - th / 2))
        if x < 0 or y < 0 or x + tw > small.shape[1] or y + th > small.shape[0]:
            return
        patch = small[y:y + th, x:x + tw]
        if float(cv2.matchTemplate(patch, self.template, cv2.TM_CCOEFF_NORMED)[0, 0]) >= REFRESH_SCORE:
            self.recent = patch.copy()

    def _plausible(self, box: tuple[float, ...], small: np.ndarray) -> bool:
        x, y, w, h = box
        H, W = small.shape[:2]
        if w <= 0 or h <= 0 or x + w / 2 < 0 or y + h / 2 < 0 or x + w / 2 > W or y + h / 2 > H:
            return False
        w0, h0 = self.size0 or (w, h)
        r = max(w / w0, w0 / w, h / h0, h0 / h)
        return r <= MAX_SIZE_CHANGE

    def find(self, bgr: np.ndarray, stamp: float) -> Target | None:
        small = self._small(bgr)
        box: tuple[float, ...] | None = None
        if self.kcf is not None:
            ok, b = self.kcf.update(small)
            if ok and self._plausible(b, small) and not (self._since_refresh + 1 >= REFRESH_FRAMES
                                                         and self._drifted(small, b)):
                box = b
                self._refresh(small, b)
            else:
                self.kcf = None  # lost: re-select below
        if box is None:
            if self.template is None:
                start = self._select(small)
            else:
                start = self._reselect(small)
                if start is not None:
                    self.reselections += 1
                    self.report(f"kcf_tracking: re-selected the target at t={stamp:.2f}s", event="reselected")
            if start is None:
                return None
            self._start(small, start)
            box = start
        s = self.settings.scale
        x, y, w, h = (float(v) / s for v in box)
        return Target(center=(x + w / 2, y + h / 2), box=(x, y, w, h), label="KCF")

    def summary(self) -> dict[str, Any]:
        return {**super().summary(), "reselections": self.reselections}


def _scenario(args: argparse.Namespace) -> dict[str, Any]:
    return {"blocks": 0, "labels": [], "moving_target": getattr(args, "target", "red")}


def _create(graph: Graph, ctx: AppContext, settings: Any) -> KcfTracking:
    return KcfTracking(graph, ctx, settings or KcfTrackingSettings())


SPEC = AppSpec(name="kcf_tracking", summary=__doc__.splitlines()[0].split(": ", 1)[1], create=_create,
               settings_type=KcfTrackingSettings, default_duration=20.0,
               scenario=_scenario, moving_target=MovingTarget("table", roi_flag="roi"))
