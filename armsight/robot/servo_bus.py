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


class DeviatedServoBus:
    """A bus that adds each servo's deviation (whole pulses, servo_offsets.yaml) to every command and takes it
    off every read-back: what the vendor's board does with the deviations it keeps, for a bus without them.
    The sum stays inside the servo's 0..1000."""

    def __init__(self, bus: ServoBus, deviation: dict[int, int]) -> None:
        self.inner = bus
        self.deviation = {int(k): int(v) for k, v in deviation.items()}

    def move(self, duration_s: float, targets: Sequence[tuple[int, int]]) -> None:
        self.inner.move(duration_s, [(sid, min(max(int(p) + self.deviation.get(sid, 0), 0), 1000))
                                     for sid, p in targets])

    def read_positions(self, servo_ids: Sequence[int]) -> dict[int, int]:
        back = self.inner.read_positions(servo_ids)
        return {sid: p - self.deviation.get(sid, 0) for sid, p in back.items()}

    def stop(self) -> None:
        self.inner.stop()

    def __getattr__(self, name: str):
        return getattr(self.inner, name)
