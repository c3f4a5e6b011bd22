"""The message and service classes, one module per ROS 2 package (``armsight.wire.msgs.sensor_msgs.Image``)."""

from __future__ import annotations

from dataclasses import field
from typing import Any

import numpy as np


def array(dtype: str, size: int = 0) -> Any:
    """A dataclass default: a zeroed numpy array of ``size`` elements (0: an empty sequence)."""
    return field(default_factory=lambda: np.zeros(size, dtype=dtype))


def items() -> Any:
    """A dataclass default: an empty list (sequences of strings or messages)."""
    return field(default_factory=list)
