"""What a bus-servo move message is, whichever package names it (the servo controller's
``servo_controller_msgs/ServosPosition`` and the board's ``ros_robot_controller_msgs/ServosPosition``):
``duration`` seconds over which every servo ramps linearly to its ``position``, one (id, position) element
per servo."""

from __future__ import annotations

from typing import Any


class ServoMove:
    """Mixin of the ServosPosition classes (their fields are their definitions')."""

    duration: float
    position: list[Any]

    def pulses(self) -> list[tuple[int, int]]:
        """(servo id, pulse) of each servo the move names, positions rounded to whole pulses."""
        return [(int(p.id), int(round(float(p.position)))) for p in self.position]
