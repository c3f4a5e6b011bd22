"""The real world's clock (the simulator has its own, in :mod:`armsight.sim`): wall time, real sleeping."""

from __future__ import annotations

import time


class WallClock:
    """Monotonic seconds; ``sleep`` really waits. Satisfies :class:`armsight.bringup.world.Clock`."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)
