"""Quality of service, in rclpy's names: what a transport needs to know about a topic's endpoints.

The in-process transport delivers every message at once and in order, so depth and reliability change
nothing there; they are carried on each endpoint of the registry's topic entries so that a network
transport can map them (camera images best effort keeping the latest, commands reliable). Durability is
honoured in-process: a TRANSIENT_LOCAL subscriber joining late gets the last ``depth`` messages of a
TRANSIENT_LOCAL publisher (the servo controller's state, which an app needs before its first move).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from armsight.errors import ConfigError


class ReliabilityPolicy(Enum):
    RELIABLE = "reliable"
    BEST_EFFORT = "best_effort"


class HistoryPolicy(Enum):
    KEEP_LAST = "keep_last"
    KEEP_ALL = "keep_all"


class DurabilityPolicy(Enum):
    VOLATILE = "volatile"
    TRANSIENT_LOCAL = "transient_local"


@dataclass(frozen=True)
class QoSProfile:
    depth: int = 10
    reliability: ReliabilityPolicy = ReliabilityPolicy.RELIABLE
    history: HistoryPolicy = HistoryPolicy.KEEP_LAST
    durability: DurabilityPolicy = DurabilityPolicy.VOLATILE

    def __post_init__(self) -> None:
        if int(self.depth) < 0:
            raise ConfigError("QoS depth must not be negative", key="depth", value=self.depth)

    def as_dict(self) -> dict[str, object]:
        return {"depth": self.depth, "reliability": self.reliability.value, "history": self.history.value,
                "durability": self.durability.value}


# rclpy's presets (the sensor-data one as rclpy defines it: best effort, the last 5).
qos_profile_default = QoSProfile()
qos_profile_sensor_data = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
# Ours: a camera stream where the latest frame wins, and a latched state a late subscriber still gets.
qos_profile_latest_image = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
qos_profile_latched_state = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def as_qos(qos: QoSProfile | int) -> QoSProfile:
    """rclpy accepts a bare depth wherever it takes a profile."""
    if isinstance(qos, QoSProfile):
        return qos
    if isinstance(qos, bool) or not isinstance(qos, int):
        raise ConfigError("qos_profile must be a QoSProfile or a history depth", key="qos_profile", value=qos)
    return QoSProfile(depth=qos)
