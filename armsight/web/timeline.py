"""What the dashboard's live plots are made of, kept in the executor's thread from what the app already
reports: the sorting timeline (per block: first seen, picked, placed or skipped, with the durations between)
and the tracking error (pixels from the image centre, per frame).

A block is "seen" when a block of its label first appeared within :data:`SEEN_RADIUS_M` of where it was then
picked (the app's ``~/objects``: every detection of every look); its number and its pick, place and skip
come from the app's events.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

SEEN_RADIUS_M = 0.02
SPOTS_KEEP = 500  # first sightings remembered (a block per spot; a long run forgets the oldest)
BLOCKS_KEEP = 200  # timeline rows kept
ERRORS_KEEP = 900  # tracking-error points kept (30 s at 30 fps)


def _xy(obj: Any) -> tuple[float, float] | None:
    """A detection's table position (x, y) when it has one (armsight_msgs/ObjectInfo)."""
    pos = obj.position
    if not obj.position_valid:
        return None
    return float(pos[0]), float(pos[1])


class SortingTimeline:
    def __init__(self) -> None:
        self.spots: deque[tuple[str, float, float, float]] = deque(maxlen=SPOTS_KEEP)  # label, x, y, first t
        self.blocks: dict[int, dict[str, Any]] = {}
        self.version = 0  # changes whenever a row does

    def on_objects(self, stamp: float, objects: Any) -> None:
        for o in objects:
            xy = _xy(o)
            if xy is None:
                continue
            if not any(lab == o.label and math.dist(xy, (x, y)) < SEEN_RADIUS_M for lab, x, y, _ in self.spots):
                self.spots.append((str(o.label), xy[0], xy[1], float(stamp)))

    def _seen(self, label: str, position: Any) -> float | None:
        if not position:
            return None
        near = [t for lab, x, y, t in self.spots if lab == label and math.dist((x, y), position[:2]) < SEEN_RADIUS_M]
        return min(near) if near else None

    def on_event(self, e: dict[str, Any]) -> None:
        kind, block = e.get("event"), e.get("block")
        if kind not in ("pick", "placed", "skipped", "slipped", "blocked") or not isinstance(block, int):
            return
        row = self.blocks.get(block)
        if row is None:
            row = self.blocks[block] = {"block": block, "label": e.get("label"), "seen": None, "picked": None,
                                        "placed": None, "skipped": None, "result": "waiting", "attempts": 0}
            while len(self.blocks) > BLOCKS_KEEP:
                del self.blocks[min(self.blocks)]
        t = float(e.get("t", 0.0))
        if kind == "pick":
            row["attempts"] = int(e.get("attempt", row["attempts"] + 1))
            if row["picked"] is None:
                row["picked"] = t
                seen = self._seen(str(e.get("label")), e.get("position"))
                row["seen"] = t if seen is None else min(seen, t)
            row["result"] = "picking"
        elif kind == "placed":
            row["placed"], row["result"] = t, "placed"
        elif kind == "skipped":
            row["skipped"], row["result"] = t, "skipped"
            row["reason"] = e.get("reason")
        else:
            row["result"] = kind  # slipped / blocked: a retry follows
        for a, b, name in (("seen", "picked", "wait_s"), ("picked", "placed", "pick_place_s")):
            if row[a] is not None and row[b] is not None:
                row[name] = round(row[b] - row[a], 3)
        self.version += 1

    def rows(self) -> list[dict[str, Any]]:
        return [self.blocks[k] for k in sorted(self.blocks)]


class TrackingErrors:
    """The tracking error per frame from a tracking app's records (``app.state``: TrackingState): ``(t, px)``
    with ``px`` None on a frame the target was lost. ``seq`` counts every point ever added."""

    def __init__(self) -> None:
        self.points: deque[tuple[float, float | None]] = deque(maxlen=ERRORS_KEEP)
        self.seq = 0
        self._frames = 0  # the app's frame count as last read

    def update(self, state: Any, size: tuple[int, int] | None) -> None:
        frames = int(getattr(state, "frames", 0))
        fresh = min(max(0, frames - self._frames), len(state.records))
        self._frames = frames
        if not fresh or size is None:
            return
        w, h = size
        for rec in list(state.records)[len(state.records) - fresh:]:
            err = None if rec.center is None else round(math.hypot(rec.center[0] - w / 2, rec.center[1] - h / 2), 2)
            self.points.append((round(float(rec.stamp), 3), err))
            self.seq += 1

    def since(self, seq: int) -> list[tuple[float, float | None]]:
        n = min(max(0, self.seq - seq), len(self.points))
        return list(self.points)[len(self.points) - n:] if n else []
