"""builtin_interfaces."""

from __future__ import annotations

from dataclasses import dataclass

from armsight.wire.registry import Message, message

NS_PER_S = 1_000_000_000


@message("builtin_interfaces/msg/Time")
@dataclass(eq=False)
class Time(Message):
    sec: int = 0
    nanosec: int = 0

    @classmethod
    def from_seconds(cls, t: float) -> Time:
        """``t`` seconds, rounded to the nanosecond (nanosec always in 0..999_999_999, also for t < 0)."""
        return cls.from_nanoseconds(round(t * NS_PER_S))

    @classmethod
    def from_nanoseconds(cls, ns: int) -> Time:
        sec, nanosec = divmod(int(ns), NS_PER_S)
        return cls(sec, nanosec)

    def to_seconds(self) -> float:
        return self.sec + self.nanosec / NS_PER_S

    def to_nanoseconds(self) -> int:
        return self.sec * NS_PER_S + self.nanosec
