"""kcf_tracking: follow whatever is in --roi X,Y,W,H with a KCF tracker, noticing loss and re-selecting.

As the course does: OpenCV's KCF tracker (``cv2.TrackerKCF_create``) runs on the frame scaled to a quarter
of its resolution (half of each side), initialised from the chosen region, and the box's centre is kept at
the image centre with the course's KCF gains (base P = 0.05, reach P = 0.00006). Loss is noticed when KCF
says so or when its box leaves the image or changes size implausibly; the target is then re-selected by
searching the frame for the region's first appearance (normalised cross-correlation) and KCF starts again
there. ``~/set_roi`` (a string "X,Y,W,H") re-selects by hand, as the course's mouse selection does.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from armsight.apps._tracking import Target, TrackingApp
from armsight.apps.base import AppContext, AppSpec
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
class KcfTrackingSettings:
    roi: tuple[int, int, int, int] = (280, 200, 80, 80)
    scale: float = SCALE
    reselect_score: float = RESELECT_SCORE
    tracker: TrackerSettings = TrackerSettings(gains=KCF_TRACKING_GAINS)


class KcfTracking(TrackingApp):
    def __init__(self, graph: Graph, ctx: AppContext, settings: KcfTrackingSettings) -> None:
        super().__init__(graph, ctx, "kcf_tracking", settings.tracker)
        self.settings = settings
        self.kcf: Any = None
        self.template: np.ndarray | None = None  # the chosen region's look, at the tracker's scale
        self.size0: tuple[float, float] | None = None
        self.roi = settings.roi
        self.reselections = 0
        self.create_service(SetStringList, "~/set_roi", self._on_set_roi)

    def _on_set_roi(self, req: SetStringList.Request, resp: SetStringList.Response) -> SetStringList.Response:
        try:
            self.roi = parse_roi(",".join(req.data) if len(req.data) > 1 else (req.data or [""])[0])
        except ConfigError as exc:
            resp.success, resp.message = False, str(exc)
            return resp
        self.kcf = self.template = None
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
        return x, y, w, h

    def _reselect(self, small: np.ndarray) -> tuple[int, int, int, int] | None:
        if self.template is None:
            return None
        th, tw = self.template.shape[:2]
        if th > small.shape[0] or tw > small.shape[1]:
            return None
        score = cv2.matchTemplate(small, self.template, cv2.TM_CCOEFF_NORMED)
        _, best, _, (x, y) = cv2.minMaxLoc(score)
        return (x, y, tw, th) if best >= self.settings.reselect_score else None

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
        if self.kcf is None:
            start = self._select(small) if self.template is None else self._reselect(small)
            if start is None:
                return None
            self._start(small, start)
            box = start
        else:
            ok, b = self.kcf.update(small)
            if ok and self._plausible(b, small):
                box = b
            else:
                self.kcf = None
                start = self._reselect(small)
                if start is None:
                    return None
                self.reselections += 1
                self.report(f"kcf_tracking: re-selected the target at t={stamp:.2f}s", event="reselected")
                self._start(small, start)
                box = start
        s = self.settings.scale
        x, y, w, h = (float(v) / s for v in box)
        return Target(center=(x + w / 2, y + h / 2), box=(x, y, w, h), label="KCF")

    def summary(self) -> dict[str, Any]:
        return {**super().summary(), "reselections": self.reselections}


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--roi", default=None, help="X,Y,W,H of the target in the first frame, pixels")
    parser.add_argument("--target", default="red", help="under the simulator: what rides the carrier")


def _settings(args: argparse.Namespace) -> KcfTrackingSettings:
    if args.roi is None:
        return KcfTrackingSettings()
    return KcfTrackingSettings(roi=parse_roi(args.roi))


def _scenario(args: argparse.Namespace) -> dict[str, Any]:
    return {"blocks": 0, "labels": [], "moving_target": getattr(args, "target", "red")}


def _create(graph: Graph, ctx: AppContext, settings: Any) -> KcfTracking:
    return KcfTracking(graph, ctx, settings or KcfTrackingSettings())


SPEC = AppSpec(name="kcf_tracking", summary=__doc__.splitlines()[0].split(": ", 1)[1], create=_create,
               add_arguments=_add_arguments, settings=_settings, default_duration=20.0, scenario=_scenario)
