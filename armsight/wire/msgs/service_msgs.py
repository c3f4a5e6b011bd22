"""service_msgs: what a service's event messages start with (part of every service's type hash)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from armsight.wire.msgs import array
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.registry import Message, message


@message("service_msgs/msg/ServiceEventInfo")
@dataclass(eq=False)
class ServiceEventInfo(Message):
    REQUEST_SENT: ClassVar[int]
    REQUEST_RECEIVED: ClassVar[int]
    RESPONSE_SENT: ClassVar[int]
    RESPONSE_RECEIVED: ClassVar[int]

    event_type: int = 0
    stamp: Time = field(default_factory=Time)
    client_gid: np.ndarray = array("uint8", 16)
    sequence_number: int = 0
