"""A thin node graph in the style of ROS 2 (rclpy's vocabulary), deterministic under a clock.

``Graph`` holds a registry (:mod:`~armsight.graph.registry`: nodes, topics with their types and QoS,
services, parameters), an executor (:mod:`~armsight.graph.executor`: the clock, timers, tasks) and a
transport (:mod:`~armsight.graph.transport`: in-process by default). ``Node`` has ``create_publisher``,
``create_subscription``, ``create_service``, ``create_client`` (``call_async`` returns a
:class:`~armsight.graph.futures.Future`), ``create_timer``, ``create_task``, ``get_clock`` and
``get_logger``. Messages and service types are in :mod:`armsight.graph.messages`, the course's topic and
service names in :mod:`armsight.graph.names`.
"""

from armsight.graph.core import Graph
from armsight.graph.executor import ManualClock, Task, Timer
from armsight.graph.futures import Future, GraphError
from armsight.graph.node import Client, LogRecord, Node, Parameter, Publisher, Service, Subscription
from armsight.graph.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_latched_state,
    qos_profile_latest_image,
    qos_profile_sensor_data,
)
from armsight.graph.registry import resolve_name, type_name
from armsight.graph.transport import InProcessTransport, Transport

__all__ = [
    "Client", "DurabilityPolicy", "Future", "Graph", "GraphError", "HistoryPolicy", "InProcessTransport",
    "LogRecord", "ManualClock", "Node", "Parameter", "Publisher", "QoSProfile", "ReliabilityPolicy", "Service",
    "Subscription", "Task", "Timer", "Transport", "qos_profile_latched_state", "qos_profile_latest_image",
    "qos_profile_sensor_data", "resolve_name", "type_name",
]
