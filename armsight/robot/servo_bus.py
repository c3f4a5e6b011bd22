"""The servo-bus interface every arm implements (the simulator and the controller board alike).

Apps never see which one they drive. A move is ``(duration_s, [(servo_id, pulse), ...])``: each servo
follows a linear ramp from where it is to the target over the duration, as the real bus servos do.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable


@runtime_checkable
class ServoBus(Protocol):
    def move(self, duration_s: float, targets: Sequence[tuple[int, int]]) -> None:
        """Start a move; returns at once (the ramp runs on the bus's own time)."""
        ...

    def read_positions(self, servo_ids: Sequence[int]) -> dict[int, int]:
        """Positions read back from the servos themselves (never the last command)."""
        ...

    def stop(self) -> None:
        """Stop every servo where it is."""
        ...
