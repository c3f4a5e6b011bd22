"""Quality of service in rmw's vocabulary, and the QoS field of a liveliness token.

The field is ``reliability:durability:history,depth:deadline:lifespan:liveliness`` with deadline and
lifespan as ``sec,nsec`` and liveliness as ``kind,sec,nsec``; every value equal to rmw_zenoh's default is
left empty, and the others are rmw's enum numbers. ``::,10:,:,:,,`` is reliable, volatile, keep last 10.
rmw_zenoh's defaults (Jazzy): reliable, volatile, keep last 42, infinite durations, automatic liveliness.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from armsight.transport.zenoh.errors import WireFormatError


class Reliability(IntEnum):
    SYSTEM_DEFAULT = 0
    RELIABLE = 1
    BEST_EFFORT = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class Durability(IntEnum):
    SYSTEM_DEFAULT = 0
    TRANSIENT_LOCAL = 1
    VOLATILE = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class History(IntEnum):
    SYSTEM_DEFAULT = 0
    KEEP_LAST = 1
    KEEP_ALL = 2
    UNKNOWN = 3


class Liveliness(IntEnum):
    SYSTEM_DEFAULT = 0
    AUTOMATIC = 1
    MANUAL_BY_TOPIC = 3
    UNKNOWN = 4
    BEST_AVAILABLE = 5


@dataclass(frozen=True)
class Duration:
    sec: int
    nsec: int


INFINITE = Duration(9223372036, 854775807)  # rmw's RMW_DURATION_INFINITE


@dataclass(frozen=True)
class QoSProfile:
    """A publisher's or subscription's QoS. The defaults are rclpy's (reliable, volatile, keep last 10)."""

    reliability: Reliability = Reliability.RELIABLE
    durability: Durability = Durability.VOLATILE
    history: History = History.KEEP_LAST
    depth: int = 10
    deadline: Duration = INFINITE
    lifespan: Duration = INFINITE
    liveliness: Liveliness = Liveliness.AUTOMATIC
    liveliness_lease_duration: Duration = INFINITE

    def __post_init__(self) -> None:
        if self.depth < 0:
            raise ValueError(f"QoS depth must be >= 0, got {self.depth}")

    @property
    def best_effort(self) -> bool:
        return self.reliability == Reliability.BEST_EFFORT

    def to_keyexpr(self) -> str:
        d = RMW_ZENOH_DEFAULT

        def part(value: int, default: int) -> str:
            return "" if value == default else str(int(value))

        def dur(value: Duration, default: Duration) -> str:
            return f"{part(value.sec, default.sec)},{part(value.nsec, default.nsec)}"

        return ":".join([
            part(self.reliability, d.reliability),
            part(self.durability, d.durability),
            f"{part(self.history, d.history)},{part(self.depth, d.depth)}",
            dur(self.deadline, d.deadline),
            dur(self.lifespan, d.lifespan),
            part(self.liveliness, d.liveliness) + "," + dur(self.liveliness_lease_duration,
                                                            d.liveliness_lease_duration),
        ])

    @classmethod
    def from_keyexpr(cls, text: str) -> QoSProfile:
        d = RMW_ZENOH_DEFAULT
        parts = text.split(":")
        if len(parts) != 6:
            raise WireFormatError(f"a QoS field has 6 ':'-separated parts: {text!r}")
        shape = (1, 1, 2, 2, 2, 3)
        split = [p.split(",") for p in parts]
        if any(len(s) != n for s, n in zip(split, shape, strict=True)):
            raise WireFormatError(f"malformed QoS field: {text!r}")

        def num(chunk: str, default: int) -> int:
            if chunk == "":
                return int(default)
            if not chunk.isdigit():
                raise WireFormatError(f"non-numeric value {chunk!r} in QoS field {text!r}")
            return int(chunk)

        def enum(kind, chunk: str, default):
            try:
                return kind(num(chunk, default))
            except ValueError as exc:
                raise WireFormatError(f"unknown {kind.__name__} {chunk!r} in QoS field {text!r}") from exc

        def dur(pair: list[str], default: Duration) -> Duration:
            return Duration(num(pair[0], default.sec), num(pair[1], default.nsec))

        return cls(
            reliability=enum(Reliability, split[0][0], d.reliability),
            durability=enum(Durability, split[1][0], d.durability),
            history=enum(History, split[2][0], d.history),
            depth=num(split[2][1], d.depth),
            deadline=dur(split[3], d.deadline),
            lifespan=dur(split[4], d.lifespan),
            liveliness=enum(Liveliness, split[5][0], d.liveliness),
            liveliness_lease_duration=dur(split[5][1:], d.liveliness_lease_duration),
        )


# What rmw_zenoh leaves out of the field (its defaults; depth 42 where an rmw user asks for depth 0).
RMW_ZENOH_DEFAULT = QoSProfile(depth=42)

# Camera images: the latest frame wins, nothing queues behind a slow subscriber.
IMAGE_QOS = QoSProfile(reliability=Reliability.BEST_EFFORT, depth=1)
# Commands (servo targets, set points), events and state: every message arrives, in order.
RELIABLE_QOS = QoSProfile()
# rmw's services default profile, as rmw_zenoh advertises it on SS and SC tokens.
SERVICE_QOS = QoSProfile()
