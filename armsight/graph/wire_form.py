"""What the graph keeps that is not a message, as the message that carries it: a log record
(:class:`armsight.graph.node.LogRecord`) as ``rcl_interfaces/msg/Log`` on ``/rosout``, an app's progress
record as ``armsight_msgs/msg/Event`` on ``~/events``. Everything else on a topic already is its wire form
(:mod:`armsight.graph.messages`)."""

from __future__ import annotations

import json
from typing import Any

from armsight.wire.msgs.armsight_msgs import Event
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.msgs.rcl_interfaces import Log

# The graph's log levels as rcl_interfaces/msg/Log's.
LOG_LEVELS = {"DEBUG": 10, "INFO": 20, "WARN": 30, "WARNING": 30, "ERROR": 40, "FATAL": 50}


def log_message(record: Any) -> Log:
    """A graph log record as ``/rosout`` carries it."""
    return Log(Time.from_seconds(float(record.stamp)), LOG_LEVELS.get(record.level, 20), record.node,
               record.message)


def event_message(record: dict[str, Any]) -> Event:
    """An app's progress record (``t``, ``app`` and its fields) as ``~/events`` carries it."""
    fields = {k: v for k, v in record.items() if k not in ("t", "app", "event")}
    text = json.dumps(fields, default=lambda v: v.tolist() if hasattr(v, "tolist") else str(v))
    return Event(Time.from_seconds(float(record.get("t", 0.0))), str(record.get("app", "")),
                 str(record.get("event", record.get("step", ""))), text)
