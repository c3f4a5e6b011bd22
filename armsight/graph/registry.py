"""The registry: what exists on the graph (nodes, topics with their types and endpoints' QoS, services,
parameters), the part a dashboard lists and a network transport announces.

A topic's type is its ROS 2 name (``sensor_msgs/msg/Image``), read from the class's ``TYPE_NAME`` (the
graph's messages are :mod:`armsight.wire`'s classes, which carry it), so whoever declares a topic by name
alone (a network transport, a dashboard) agrees with the classes. A class without a ROS name is known by its
Python module and name.

Names resolve as in ROS 2: ``/abs/name`` stays, ``name`` becomes ``/name``, ``~/name`` becomes
``/<node name>/name``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from armsight.graph.futures import GraphError
from armsight.graph.qos import QoSProfile


def resolve_name(name: str, node_name: str | None = None, namespace: str = "") -> str:
    if not name:
        raise GraphError("empty topic or service name")
    if name.startswith("~"):
        if node_name is None:
            raise GraphError(f"private name {name!r} outside a node")
        rest = name[1:].lstrip("/")
        base = f"{namespace.rstrip('/')}/{node_name}"
        return f"{base}/{rest}" if rest else base
    if name.startswith("/"):
        return name
    return f"{namespace.rstrip('/')}/{name}"


def type_name(t: type) -> str:
    """A message or service type's name: its ROS 2 name when it has one."""
    name = getattr(t, "TYPE_NAME", None)
    if isinstance(name, str) and name:
        return name
    return f"{t.__module__}.{t.__qualname__}"


@dataclass(frozen=True)
class Endpoint:
    """A publisher or a subscription of a topic: whose, and with which QoS."""

    node: str
    qos: QoSProfile


@dataclass
class TopicEntry:
    name: str
    type_name: str
    msg_type: type  # the first class declared for it (any class of the same type name may be published)
    publishers: list[Endpoint] = field(default_factory=list)
    subscriptions: list[Endpoint] = field(default_factory=list)


@dataclass(frozen=True)
class ServiceEntry:
    name: str
    type_name: str
    srv_type: type
    node: str


class Registry:
    """Nodes (by name, any object), topics, services and parameters. Changed only from the executor's
    thread; other threads read it through ``Graph.call_soon_threadsafe``."""

    def __init__(self) -> None:
        self.nodes: dict[str, Any] = {}
        self.topics: dict[str, TopicEntry] = {}
        self.services: dict[str, ServiceEntry] = {}
        self.parameters: dict[str, dict[str, Any]] = {}  # node name -> parameter name -> value

    # ---- nodes

    def add_node(self, name: str, node: Any) -> None:
        if name in self.nodes:
            raise GraphError(f"a node named {name!r} already exists")
        self.nodes[name] = node

    def remove_node(self, name: str) -> None:
        self.nodes.pop(name, None)
        self.parameters.pop(name, None)

    # ---- topics

    def declare_topic(self, name: str, msg_type: type) -> TopicEntry:
        tname = type_name(msg_type)
        entry = self.topics.get(name)
        if entry is None:
            entry = self.topics[name] = TopicEntry(name, tname, msg_type)
        elif entry.type_name != tname:
            raise GraphError(f"topic {name} carries {entry.type_name}, not {tname}")
        return entry

    def add_endpoint(self, name: str, msg_type: type, kind: str, endpoint: Endpoint) -> TopicEntry:
        entry = self.declare_topic(name, msg_type)
        (entry.publishers if kind == "publisher" else entry.subscriptions).append(endpoint)
        return entry

    def remove_endpoint(self, name: str, kind: str, endpoint: Endpoint) -> None:
        entry = self.topics.get(name)
        if entry is None:
            return
        endpoints = entry.publishers if kind == "publisher" else entry.subscriptions
        if endpoint in endpoints:
            endpoints.remove(endpoint)

    def topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        """As rclpy's ``get_topic_names_and_types``: (name, [type name]) sorted by name."""
        return sorted((n, [e.type_name]) for n, e in self.topics.items())

    # ---- services

    def add_service(self, name: str, srv_type: type, node: str) -> ServiceEntry:
        if name in self.services:
            raise GraphError(f"service {name} already exists")
        entry = self.services[name] = ServiceEntry(name, type_name(srv_type), srv_type, node)
        return entry

    def remove_service(self, name: str) -> None:
        self.services.pop(name, None)

    def service_names_and_types(self) -> list[tuple[str, list[str]]]:
        return sorted((n, [e.type_name]) for n, e in self.services.items())

    # ---- parameters

    def declare_parameter(self, node: str, name: str, value: Any) -> Any:
        params = self.parameters.setdefault(node, {})
        if name in params:
            raise GraphError(f"parameter {name!r} of {node} is already declared")
        params[name] = value
        return value

    def get_parameter(self, node: str, name: str) -> Any:
        try:
            return self.parameters[node][name]
        except KeyError:
            raise GraphError(f"parameter {name!r} of {node} is not declared") from None

    def set_parameter(self, node: str, name: str, value: Any) -> None:
        self.get_parameter(node, name)
        self.parameters[node][name] = value

    # ---- a picture of it all

    def describe(self) -> dict[str, Any]:
        """Plain data (JSON-ready): nodes, topics with types and endpoints' QoS, services, parameters."""
        return {
            "nodes": sorted(self.nodes),
            "topics": [{"name": e.name, "type": e.type_name,
                        "publishers": [{"node": p.node, "qos": p.qos.as_dict()} for p in e.publishers],
                        "subscriptions": [{"node": s.node, "qos": s.qos.as_dict()} for s in e.subscriptions]}
                       for _, e in sorted(self.topics.items())],
            "services": [{"name": e.name, "type": e.type_name, "node": e.node}
                         for _, e in sorted(self.services.items())],
            "parameters": {n: dict(p) for n, p in sorted(self.parameters.items())},
        }
