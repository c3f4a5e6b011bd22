"""The one place the kinematics service meets the pose-target search
(:func:`armsight.robot.pose_target.set_pose_target`)."""

from __future__ import annotations

from collections.abc import Sequence

from armsight.graph.messages import SetPoseTarget
from armsight.robot.pose_target import set_pose_target
from armsight.robot.profile import RobotProfile


def solve_pose_target(req: SetPoseTarget.Request, current_pulses: Sequence[int], profile: RobotProfile,
                      resp: SetPoseTarget.Response) -> SetPoseTarget.Response:
    """Fill ``resp`` for ``req`` from the current pulses; ``success`` False (with the reason) when unreachable."""
    res = set_pose_target(list(req.position), req.pitch, list(req.pitch_range), req.resolution,
                          current_pulses=list(current_pulses), roll=req.roll, profile=profile)
    resp.current_pulses = [int(p) for p in current_pulses]
    resp.success = bool(res.reachable)
    if res.reachable:
        resp.pulses = [int(p) for p in res.pulses]
        resp.pitch = float(res.pitch_deg)
    else:
        resp.message = res.reason or "unreachable"
    return resp
