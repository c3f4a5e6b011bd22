"""kinematics_msgs: the vendor's kinematics node (``/kinematics/set_pose_target``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armsight.wire.msgs import array
from armsight.wire.registry import Message, Service, service


@service("kinematics_msgs/srv/SetRobotPose")
class SetRobotPose(Service):
    @dataclass(eq=False)
    class Request(Message):
        position: np.ndarray = array("float64")
        pitch: float = 0.0
        pitch_range: np.ndarray = array("float64")
        resolution: float = 0.0
        duration: float = 0.0

    @dataclass(eq=False)
    class Response(Message):
        success: bool = False
        pulse: np.ndarray = array("uint16")
        current_pulse: np.ndarray = array("uint16")
        rpy: np.ndarray = array("float64")
        min_variation: float = 0.0
