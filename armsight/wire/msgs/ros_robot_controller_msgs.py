"""ros_robot_controller_msgs: the vendor's board node (``/ros_robot_controller/bus_servo/set_position``).

Its text is not in ../shared/jetarm.md; the definition shipped here is armsight's reading of it (see the
``.msg`` files).
"""

from __future__ import annotations

from dataclasses import dataclass

from armsight.wire.msgs import items
from armsight.wire.registry import Message, message


@message("ros_robot_controller_msgs/msg/ServoPosition")
@dataclass(eq=False)
class ServoPosition(Message):
    id: int = 0
    position: int = 0


@message("ros_robot_controller_msgs/msg/ServosPosition")
@dataclass(eq=False)
class ServosPosition(Message):
    duration: float = 0.0
    position: list[ServoPosition] = items()
