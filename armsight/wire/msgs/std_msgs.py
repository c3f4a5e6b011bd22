"""std_msgs: the header and the scalar messages armsight publishes."""

from __future__ import annotations

from dataclasses import dataclass, field

from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.registry import Message, message


@message("std_msgs/msg/Header")
@dataclass(eq=False)
class Header(Message):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""

    @classmethod
    def at(cls, seconds: float, frame_id: str = "") -> Header:
        """A header stamped ``seconds`` on the graph's clock (to the nanosecond)."""
        return cls(Time.from_seconds(seconds), frame_id)

    @property
    def stamp_s(self) -> float:
        """The stamp in seconds."""
        return self.stamp.to_seconds()


@message("std_msgs/msg/String")
@dataclass(eq=False)
class String(Message):
    data: str = ""


@message("std_msgs/msg/Bool")
@dataclass(eq=False)
class Bool(Message):
    data: bool = False


@message("std_msgs/msg/Float64")
@dataclass(eq=False)
class Float64(Message):
    data: float = 0.0


@message("std_msgs/msg/UInt16")
@dataclass(eq=False)
class UInt16(Message):
    data: int = 0


@message("std_msgs/msg/Empty")
@dataclass(eq=False)
class Empty(Message):
    pass
