"""rosgraph_msgs: the simulated clock on /clock."""

from __future__ import annotations

from dataclasses import dataclass, field

from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.registry import Message, message


@message("rosgraph_msgs/msg/Clock")
@dataclass(eq=False)
class Clock(Message):
    clock: Time = field(default_factory=Time)
