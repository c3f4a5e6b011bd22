"""servo_controller_msgs: the vendor's servo controller (targets on /servo_controller, read-back on
/controller_manager/servo_states)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from armsight.wire.msgs import items
from armsight.wire.msgs.servo_move import ServoMove
from armsight.wire.msgs.std_msgs import Header
from armsight.wire.registry import Message, message

PULSE_UNIT = "pulse"  # position_unit in the course's calls (the only unit armsight's controller takes)


@message("servo_controller_msgs/msg/ServoPosition")
@dataclass(eq=False)
class ServoPosition(Message):
    id: int = 0
    position: float = 0.0


@message("servo_controller_msgs/msg/ServosPosition")
@dataclass(eq=False)
class ServosPosition(ServoMove, Message):
    duration: float = 0.0
    position_unit: str = ""
    position: list[ServoPosition] = items()

    @classmethod
    def of_pulses(cls, duration: float, pulses: Iterable[tuple[int, int]]) -> ServosPosition:
        """A move of each (servo id, pulse) over ``duration`` seconds, in the unit "pulse"."""
        return cls(float(duration), PULSE_UNIT, [ServoPosition(int(i), float(p)) for i, p in pulses])


@message("servo_controller_msgs/msg/ServoState")
@dataclass(eq=False)
class ServoState(Message):
    id: int = 0
    goal: int = 0
    position: int = 0
    error: int = 0
    voltage: int = 0


@message("servo_controller_msgs/msg/ServoStateList")
@dataclass(eq=False)
class ServoStateList(Message):
    header: Header = field(default_factory=Header)
    servo_state: list[ServoState] = items()

    def positions(self) -> dict[int, int]:
        """Servo id -> read-back pulse."""
        return {s.id: s.position for s in self.servo_state}
