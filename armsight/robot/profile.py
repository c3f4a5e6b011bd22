"""The robot profile: the one source of truth for joints, servos, pulse maps, limits, links and mounts.

Kinematics, the simulator model and the board driver all read from a :class:`RobotProfile`; nothing
else in the package hard-codes a link length or a pulse map. The numbers are data, one YAML file per arm
(``armsight/robot/profiles/``), read by :mod:`armsight.robot.profile_registry`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armsight.errors import ConfigError

# The vendor widens each joint limit by this much to absorb numerical noise.
LIMIT_TOLERANCE_DEG = 0.2


@dataclass(frozen=True)
class JointSpec:
    """One revolute joint driven by one bus servo, with its pulse map:
    angle_deg = sign * deg_per_pulse * (pulse - pulse_centre) + offset_deg, pulses in pulse_min..pulse_max."""

    name: str
    servo_id: int
    sign: float
    offset_deg: float
    lower_deg: float
    upper_deg: float
    servo_model: str
    description: str
    deg_per_pulse: float
    pulse_min: int
    pulse_max: int
    pulse_centre: int

    def angle_deg(self, pulse: float | np.ndarray) -> float | np.ndarray:
        return self.sign * self.deg_per_pulse * (np.asarray(pulse, dtype=float) - self.pulse_centre) + self.offset_deg

    def pulse(self, angle_deg: float | np.ndarray) -> float | np.ndarray:
        return ((np.asarray(angle_deg, dtype=float) - self.offset_deg) / (self.sign * self.deg_per_pulse)
                + self.pulse_centre)

    def within_limits(self, angle_deg: float | np.ndarray) -> bool | np.ndarray:
        a = np.asarray(angle_deg, dtype=float)
        return (a >= self.lower_deg - LIMIT_TOLERANCE_DEG) & (a <= self.upper_deg + LIMIT_TOLERANCE_DEG)

    def pulse_in_range(self, pulse: float) -> bool:
        return self.pulse_min <= pulse <= self.pulse_max


@dataclass(frozen=True)
class GripperSpec:
    """The two-finger gripper on its own servo. A higher pulse closes it."""

    servo_id: int
    open_pulse: int
    cube_closed_pulse: int  # firm hold on one of the catalogue's cubes
    full_closed_pulse: int  # also the power-up value
    servo_model: str
    deg_per_pulse: float
    pulse_min: int
    pulse_max: int

    def pulse_in_range(self, pulse: float) -> bool:
        return self.pulse_min <= pulse <= self.pulse_max


@dataclass(frozen=True)
class Links:
    """Link lengths in metres."""

    base_height: float  # table to shoulder axis
    link1: float  # shoulder to elbow
    link2: float  # elbow to wrist
    link3: float  # wrist axis to the gripper mount
    tool: float  # gripper mount to the point between the finger tips

    @property
    def tool_length(self) -> float:
        """Wrist pitch axis to the tool point."""
        return self.link3 + self.tool


@dataclass(frozen=True)
class NamedPoses:
    """Arm poses the course's apps use (pulses for servos 1..5) and the pick/retreat geometry."""

    observation: tuple[int, ...]
    home: tuple[int, ...]
    pick_pitch_deg: float
    pitch_range_deg: tuple[float, float]
    retreat_position: tuple[float, float, float]
    retreat_pitch_deg: float


@dataclass(frozen=True)
class RobotProfile:
    """One arm, as its profile file states it (``armsight/robot/profiles/NAME.yaml``)."""

    name: str
    description: str
    joints: tuple[JointSpec, ...]
    gripper: GripperSpec
    links: Links
    T_tool_cam: np.ndarray  # pose of the wrist camera in the tool frame (camera z = tool x = approach axis)
    poses: NamedPoses
    # Bus servos at full speed (used as the simulator's speed cap).
    max_speed_deg_per_s: float

    @property
    def arm_servo_ids(self) -> tuple[int, ...]:
        return tuple(j.servo_id for j in self.joints)

    @property
    def all_servo_ids(self) -> tuple[int, ...]:
        return (*self.arm_servo_ids, self.gripper.servo_id)

    def joint(self, servo_id: int) -> JointSpec:
        for j in self.joints:
            if j.servo_id == servo_id:
                return j
        raise ConfigError("no such arm servo id", key="servo_id", value=servo_id)

    def angles_deg(self, pulses: np.ndarray | list[float]) -> np.ndarray:
        """Joint angles (degrees, kinematic convention) from pulses of servos 1..5; works on (..., 5)."""
        p = np.asarray(pulses, dtype=float)
        if p.shape[-1] != len(self.joints):
            raise ConfigError(f"expected {len(self.joints)} arm pulses", key="pulses", value=p.tolist())
        return np.stack([j.angle_deg(p[..., i]) for i, j in enumerate(self.joints)], axis=-1)

    def pulses(self, angles_deg: np.ndarray | list[float]) -> np.ndarray:
        """Pulses (float, unrounded) of servos 1..5 from joint angles in degrees; works on (..., 5)."""
        a = np.asarray(angles_deg, dtype=float)
        return np.stack([j.pulse(a[..., i]) for i, j in enumerate(self.joints)], axis=-1)

    def within_limits(self, angles_deg: np.ndarray) -> np.ndarray:
        """Boolean mask over the leading axes: every joint inside its limits."""
        a = np.asarray(angles_deg, dtype=float)
        ok = np.ones(a.shape[:-1], dtype=bool)
        for i, j in enumerate(self.joints):
            ok &= j.within_limits(a[..., i])
        return ok
