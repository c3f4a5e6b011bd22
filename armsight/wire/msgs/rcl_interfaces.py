"""rcl_interfaces: log records on /rosout."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.registry import Message, message


@message("rcl_interfaces/msg/Log")
@dataclass(eq=False)
class Log(Message):
    # the levels (set from the definition's constants; declared for type checkers)
    DEBUG: ClassVar[int]
    INFO: ClassVar[int]
    WARN: ClassVar[int]
    ERROR: ClassVar[int]
    FATAL: ClassVar[int]

    stamp: Time = field(default_factory=Time)
    level: int = 0
    name: str = ""
    msg: str = ""
    file: str = ""
    function: str = ""
    line: int = 0
