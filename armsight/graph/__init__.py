"""A thin in-process node graph in the style of ROS 2 (rclpy's vocabulary), deterministic under a clock.

``Graph`` holds the clock, topics, services, timers and tasks; ``Node`` has ``create_publisher``,
``create_subscription``, ``create_service``, ``create_client``, ``create_timer``, ``create_task``,
``get_clock`` and ``get_logger``. Messages and service types are in :mod:`armsight.graph.messages`, the
course's topic and service names in :mod:`armsight.graph.names`. No threads, no discovery: a distributed
transport can go under the same API later.
"""

from armsight.graph.core import (
    Client,
    Graph,
    GraphError,
    LogRecord,
    ManualClock,
    Node,
    Publisher,
    Service,
    Subscription,
    Task,
    Timer,
    resolve_name,
)

__all__ = [
    "Client", "Graph", "GraphError", "LogRecord", "ManualClock", "Node", "Publisher", "Service",
    "Subscription", "Task", "Timer", "resolve_name",
]
