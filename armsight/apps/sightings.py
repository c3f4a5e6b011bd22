"""Which colours an app has seen, so that one it never sees is reported instead of silently never picked.

A colour range that matches nothing under this camera's light (a lab_config.yaml tuned elsewhere, a block of
another shade) ends a run with nothing found and no word why. ``Sightings`` notices: once ``after_s`` seconds
of frames have passed since the first one without a colour ever being seen, it names that colour once.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any


@dataclass
class Sightings:
    colours: dict[str, Any]  # the labels looked for -> their LabRange (None: not known); colours, not tags
    after_s: float = 10.0  # 0: never report
    first_t: float | None = None
    seen: set[str] = field(default_factory=set)
    reported: set[str] = field(default_factory=set)

    def update(self, t: float, labels: Iterable[str]) -> list[str]:
        """Record a frame at ``t`` (seconds) with the labels found in it; the colours that have just become
        overdue (never seen, ``after_s`` after the first frame), each returned once."""
        if self.first_t is None:
            self.first_t = t
        self.seen.update(labels)
        if self.after_s <= 0 or t - self.first_t < self.after_s:
            return []
        overdue = [c for c in self.colours if c not in self.seen and c not in self.reported]
        self.reported.update(overdue)
        return overdue

    def note(self, t: float, labels: Iterable[str], logger: Any) -> None:
        """:meth:`update`, each newly overdue colour logged as a warning (an app's ``get_logger()``)."""
        for colour in self.update(t, labels):
            logger.warning(self.message(colour))

    def message(self, colour: str) -> str:
        where = ""
        lab_range = self.colours.get(colour)
        if lab_range is not None:
            where = f" (min {list(lab_range.lower)}, max {list(lab_range.upper)})"
        return (f"{colour} not seen in {self.after_s:g} s of frames: if a {colour} block is in view, its "
                f"lab_config.yaml range{where} does not match this camera's light; tune it with "
                "armsight calibrate colors or run color_threshold to see its mask")
