"""Small rigid-transform helpers. Naming: ``T_a_b`` is the pose of frame b in frame a (maps b to a)."""

from __future__ import annotations

import numpy as np


def rot_x(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def make_T(R: np.ndarray, t: np.ndarray | list[float]) -> np.ndarray:
    """4x4 homogeneous transform from a 3x3 rotation and a translation."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(t, dtype=float)
    return T


def invert_T(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform without a general matrix inverse."""
    R = T[:3, :3]
    Ti = np.eye(4)
    Ti[:3, :3] = R.T
    Ti[:3, 3] = -R.T @ T[:3, 3]
    return Ti


def transform_points(T: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Apply T to points of shape (3,) or (N, 3)."""
    p = np.asarray(p, dtype=float)
    return p @ T[:3, :3].T + T[:3, 3]


def is_rotation(R: np.ndarray, tol: float = 1e-4) -> bool:
    R = np.asarray(R, dtype=float)
    return R.shape == (3, 3) and bool(np.allclose(R.T @ R, np.eye(3), atol=tol)) and \
        abs(np.linalg.det(R) - 1.0) < tol


def rpy_from_R(R: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in radians for R = Rz(yaw) Ry(pitch) Rx(roll).

    Pitch is returned in [-pi/2, pi/2] (positive pitch turns x down, as the course's tool pitch does).
    At pitch = +-90 degrees roll and yaw are not separable; kinematics reports them from the joints.
    """
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    roll = float(np.arctan2(R[2, 1], R[2, 2]))
    yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    return roll, pitch, yaw


def rotation_angle_deg(Ra: np.ndarray, Rb: np.ndarray) -> float:
    """The angle of the rotation that takes Ra to Rb, in degrees."""
    c = (np.trace(np.asarray(Ra).T @ np.asarray(Rb)) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
