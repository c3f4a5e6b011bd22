"""Forward kinematics of the JetArm in the course's convention (``shared/jetarm.md``).

Angles are degrees at the API and radians inside. Everything accepts a batch: angles of shape (..., 5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armsight.robot.profile import RobotProfile


@dataclass(frozen=True)
class ToolPose:
    position: np.ndarray  # (3,) metres, world frame
    pitch_deg: float  # 90 = pointing straight down, positive = tilted down
    roll_deg: float
    yaw_deg: float
    T_world_tool: np.ndarray  # (4, 4)


def tool_rotation(yaw_rad: np.ndarray, pitch_rad: np.ndarray, roll_rad: np.ndarray) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), batched: returns (..., 3, 3). The tool's x axis is the approach."""
    cy, sy = np.cos(yaw_rad), np.sin(yaw_rad)
    cp, sp = np.cos(pitch_rad), np.sin(pitch_rad)
    cr, sr = np.cos(roll_rad), np.sin(roll_rad)
    R = np.empty(np.shape(yaw_rad) + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def fk_position_pitch(angles_deg: np.ndarray, profile: RobotProfile) -> tuple[np.ndarray, np.ndarray]:
    """Tool position (..., 3) and pitch in degrees (...) from joint angles (..., 5)."""
    a = np.asarray(angles_deg, dtype=float)
    t1, t2, t3, t4 = (np.radians(a[..., i]) for i in range(4))
    L = profile.links
    a2 = -t2
    a3 = -(t2 + t3)
    e = -(t2 + t3 + t4) - np.pi / 2
    r = L.link1 * np.cos(a2) + L.link2 * np.cos(a3) + L.tool_length * np.cos(e)
    z = L.base_height + L.link1 * np.sin(a2) + L.link2 * np.sin(a3) + L.tool_length * np.sin(e)
    pos = np.stack([r * np.cos(t1), r * np.sin(t1), z], axis=-1)
    pitch_deg = 90.0 + a[..., 1] + a[..., 2] + a[..., 3]
    return pos, pitch_deg


def fk_T_world_tool(angles_deg: np.ndarray, profile: RobotProfile) -> np.ndarray:
    """Full tool pose(s) (..., 4, 4) from joint angles (..., 5)."""
    a = np.asarray(angles_deg, dtype=float)
    pos, pitch_deg = fk_position_pitch(a, profile)
    T = np.zeros(a.shape[:-1] + (4, 4))
    T[..., :3, :3] = tool_rotation(np.radians(a[..., 0]), np.radians(pitch_deg), np.radians(a[..., 4]))
    T[..., :3, 3] = pos
    T[..., 3, 3] = 1.0
    return T


def forward_kinematics(angles_deg: np.ndarray | list[float], profile: RobotProfile) -> ToolPose:
    a = np.asarray(angles_deg, dtype=float)
    T = fk_T_world_tool(a, profile)
    _, pitch = fk_position_pitch(a, profile)
    return ToolPose(position=T[:3, 3].copy(), pitch_deg=float(pitch), roll_deg=float(a[4]),
                    yaw_deg=float(a[0]), T_world_tool=T)


def forward_kinematics_pulses(pulses: np.ndarray | list[float], profile: RobotProfile) -> ToolPose:
    return forward_kinematics(profile.angles_deg(pulses), profile)


def camera_pose(angles_deg: np.ndarray | list[float], profile: RobotProfile,
                T_tool_cam: np.ndarray | None = None) -> np.ndarray:
    """T_world_cam: the tool pose composed with the hand-camera transform (profile's unless given)."""
    T_tc = profile.T_tool_cam if T_tool_cam is None else T_tool_cam
    return fk_T_world_tool(np.asarray(angles_deg, dtype=float), profile) @ T_tc


def camera_pose_pulses(pulses: np.ndarray | list[float], profile: RobotProfile,
                       T_tool_cam: np.ndarray | None = None) -> np.ndarray:
    return camera_pose(profile.angles_deg(pulses), profile, T_tool_cam)
