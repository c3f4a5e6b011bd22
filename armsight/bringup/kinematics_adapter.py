"""The one place the kinematics service meets the KINEMATICS engineer's pose-target search.

:func:`solve_pose_target` turns a :class:`SetPoseTarget.Request` and the current pulses into
``(pulses5, pitch)`` or None (unreachable), calling :func:`armsight.robot.pose_target.set_pose_target`.
"""

from __future__ import annotations

from collections.abc import Sequence

from armsight.errors import ArmsightError
from armsight.graph.messages import SetPoseTarget
from armsight.robot.profile import RobotProfile


def solve_pose_target(req: SetPoseTarget.Request, current_pulses: Sequence[int],
                      profile: RobotProfile) -> tuple[list[int], float] | None:
    try:
        from armsight.robot import pose_target
    except ImportError as exc:
        raise ArmsightError("kinematics is not available yet (armsight.robot.pose_target)") from exc
    result = pose_target.set_pose_target(
        list(req.position), req.pitch, list(req.pitch_range), req.resolution,
        current_pulses=list(current_pulses), roll=req.roll, profile=profile)
    if result is None or not getattr(result, "success", True):
        return None
    return [int(p) for p in result.pulses], float(result.pitch)
