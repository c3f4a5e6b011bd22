"""Keeping a detection's index across frames: the vendor's reorder rule.

A detection of the current frame keeps the index of a previous one with the same label whose centre lies
within ``max_distance_px`` (20 px in the course); of several candidates the nearest wins, and a previous
index is given to at most one current detection. Every other detection takes the lowest index that is free
(not kept by any matched detection in this frame). Indices of detections that vanished become free again.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

REORDER_DISTANCE_PX = 20.0


@dataclass(frozen=True)
class Tracked:
    index: int
    label: str
    center: tuple[float, float]


def reorder(previous: Sequence[Tracked], labels: Sequence[str], centers: Sequence[tuple[float, float]],
            max_distance_px: float = REORDER_DISTANCE_PX) -> list[int]:
    """Indices for the current detections (``labels[i]`` at ``centers[i]``), given last frame's."""
    n = len(labels)
    out: list[int | None] = [None] * n
    pairs = []
    for i, (lab, c) in enumerate(zip(labels, centers, strict=True)):
        for p in previous:
            if p.label == lab:
                d = float(np.hypot(c[0] - p.center[0], c[1] - p.center[1]))
                if d <= max_distance_px:
                    pairs.append((d, i, p.index))
    # Nearest pairs first, so that two blocks drifting past each other keep their own indices.
    pairs.sort()
    taken: set[int] = set()
    for _, i, idx in pairs:
        if out[i] is None and idx not in taken:
            out[i] = idx
            taken.add(idx)
    nxt = 0
    for i in range(n):
        if out[i] is None:
            while nxt in taken:
                nxt += 1
            out[i] = nxt
            taken.add(nxt)
    return [int(x) for x in out]  # type: ignore[arg-type]


@dataclass
class IndexKeeper:
    """Stateful form of :func:`reorder` for an app: feed each frame's detections, get stable indices."""

    max_distance_px: float = REORDER_DISTANCE_PX
    tracked: list[Tracked] = field(default_factory=list)

    def update(self, labels: Sequence[str], centers: Sequence[tuple[float, float]]) -> list[int]:
        idx = reorder(self.tracked, labels, centers, self.max_distance_px)
        self.tracked = [Tracked(i, lab, (float(c[0]), float(c[1])))
                        for i, lab, c in zip(idx, labels, centers, strict=True)]
        return idx

    def reset(self) -> None:
        self.tracked = []
