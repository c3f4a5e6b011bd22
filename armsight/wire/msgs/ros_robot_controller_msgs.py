"""ros_robot_controller_msgs: the vendor's board node (``/ros_robot_controller/bus_servo/set_position``), whose
move is a :class:`~armsight.wire.msgs.servo_move.ServoMove` in pulses. The shipped text is armsight's reading of
the package (see the ``.msg`` files)."""

from __future__ import annotations

from dataclasses import dataclass

from armsight.wire.msgs import items
from armsight.wire.msgs.servo_move import ServoMove
from armsight.wire.registry import Message, message


@message("ros_robot_controller_msgs/msg/ServoPosition")
@dataclass(eq=False)
class ServoPosition(Message):
    id: int = 0
    position: int = 0  # pulses


@message("ros_robot_controller_msgs/msg/ServosPosition")
@dataclass(eq=False)
class ServosPosition(ServoMove, Message):
    duration: float = 0.0
    position: list[ServoPosition] = items()
