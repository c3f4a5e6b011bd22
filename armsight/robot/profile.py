"""The robot profile: the one source of truth for joints, servos, pulse maps, limits, links and mounts.

Kinematics, the simulator model and the board driver all read from a :class:`RobotProfile`; nothing
else in the package hard-codes a link length or a pulse map. Numbers are the real JetArm's
(``shared/jetarm.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from armsight.errors import ConfigError

DEG_PER_PULSE = 0.24
PULSE_MIN = 0
PULSE_MAX = 1000
PULSE_CENTRE = 500
# The vendor widens each joint limit by this much to absorb numerical noise.
LIMIT_TOLERANCE_DEG = 0.2


@dataclass(frozen=True)
class JointSpec:
    """One revolute joint driven by one bus servo: angle_deg = sign * 0.24 * (pulse - 500) + offset_deg."""

    name: str
    servo_id: int
    sign: float
    offset_deg: float
    lower_deg: float
    upper_deg: float
    servo_model: str
    description: str

    def angle_deg(self, pulse: float | np.ndarray) -> float | np.ndarray:
        return self.sign * DEG_PER_PULSE * (np.asarray(pulse, dtype=float) - PULSE_CENTRE) + self.offset_deg

    def pulse(self, angle_deg: float | np.ndarray) -> float | np.ndarray:
        return (np.asarray(angle_deg, dtype=float) - self.offset_deg) / (self.sign * DEG_PER_PULSE) + PULSE_CENTRE

    def within_limits(self, angle_deg: float | np.ndarray) -> bool | np.ndarray:
        a = np.asarray(angle_deg, dtype=float)
        return (a >= self.lower_deg - LIMIT_TOLERANCE_DEG) & (a <= self.upper_deg + LIMIT_TOLERANCE_DEG)


@dataclass(frozen=True)
class GripperSpec:
    """The two-finger gripper on its own servo. A higher pulse closes it."""

    servo_id: int = 10
    open_pulse: int = 200
    cube_closed_pulse: int = 540  # firm hold on a 3 cm cube
    full_closed_pulse: int = 700  # also the power-up value
    servo_model: str = "HTS-21H"


@dataclass(frozen=True)
class Links:
    """Link lengths in metres."""

    base_height: float = 0.10314916202  # table to shoulder axis (0.16314916202 on the sliding rail)
    link1: float = 0.12941763737  # shoulder to elbow
    link2: float = 0.12941763737  # elbow to wrist
    link3: float = 0.05445583202  # wrist axis to the gripper mount
    tool: float = 0.112  # gripper mount to the point between the finger tips

    @property
    def tool_length(self) -> float:
        """Wrist pitch axis to the tool point."""
        return self.link3 + self.tool


SLIDING_RAIL_BASE_HEIGHT = 0.16314916202

# Pose of the wrist camera in the tool frame (camera z = tool x = approach axis).
T_TOOL_CAM_DEFAULT = np.array(
    [[0.0, 0.0, 1.0, -0.101],
     [-1.0, 0.0, 0.0, 0.0],
     [0.0, -1.0, 0.0, 0.05],
     [0.0, 0.0, 0.0, 1.0]]
)


@dataclass(frozen=True)
class NamedPoses:
    """Arm poses the course's apps use (pulses for servos 1..5, gripper pulse)."""

    observation: tuple[int, int, int, int, int] = (500, 520, 210, 50, 500)
    home: tuple[int, int, int, int, int] = (500, 560, 130, 115, 500)
    gripper_open: int = 200
    pick_pitch_deg: float = 80.0
    pitch_range_deg: tuple[float, float] = (-90.0, 90.0)
    retreat_position: tuple[float, float, float] = (0.11, 0.0, 0.09)
    retreat_pitch_deg: float = 73.0


def _jetarm_joints() -> tuple[JointSpec, ...]:
    return (
        JointSpec("j1", 1, +1.0, 0.0, -120.0, 120.0, "HTS-35H", "base yaw"),
        JointSpec("j2", 2, -1.0, -90.0, -180.0, 0.0, "HTD-35H", "shoulder pitch"),
        JointSpec("j3", 3, -1.0, 0.0, -120.0, 120.0, "HTD-35H", "elbow pitch"),
        JointSpec("j4", 4, -1.0, -90.0, -200.0, 20.0, "HTD-35H", "wrist pitch"),
        JointSpec("j5", 5, +1.0, 0.0, -120.0, 120.0, "HX-12H", "wrist roll"),
    )


@dataclass(frozen=True)
class RobotProfile:
    name: str = "jetarm"
    joints: tuple[JointSpec, ...] = field(default_factory=_jetarm_joints)
    gripper: GripperSpec = field(default_factory=GripperSpec)
    links: Links = field(default_factory=Links)
    T_tool_cam: np.ndarray = field(default_factory=lambda: T_TOOL_CAM_DEFAULT.copy())
    poses: NamedPoses = field(default_factory=NamedPoses)
    # Bus servos: roughly 0.2 s per 60 degrees at full speed (used as the simulator's speed cap).
    max_speed_deg_per_s: float = 300.0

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

    def with_sliding_rail(self) -> RobotProfile:
        return replace(self, name=self.name + "-rail",
                       links=replace(self.links, base_height=SLIDING_RAIL_BASE_HEIGHT))


JETARM = RobotProfile()


def load_profile(sliding_rail: bool = False) -> RobotProfile:
    return JETARM.with_sliding_rail() if sliding_rail else JETARM
