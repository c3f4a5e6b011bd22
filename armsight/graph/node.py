"""Nodes in rclpy's vocabulary: ``create_publisher``, ``create_subscription``, ``create_service``,
``create_client``, ``create_timer``, ``create_task``, parameters, ``get_clock`` and ``get_logger``.

A node records what it declares in the graph's registry, moves data through the graph's transport and
runs its callbacks on the graph's executor.
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from armsight.graph.executor import ClockLike, Task, TaskStep, Timer
from armsight.graph.futures import Future, GraphError
from armsight.graph.qos import QoSProfile, as_qos
from armsight.graph.registry import Endpoint, resolve_name, type_name
from armsight.graph.transport import PublisherHandle, ServiceHandle, SubscriberHandle

if TYPE_CHECKING:
    from armsight.graph.core import Graph


@dataclass(frozen=True)
class LogRecord:
    stamp: float
    node: str
    level: str
    message: str

    def format(self) -> str:
        return f"[{self.level}] [{self.stamp:.3f}] [{self.node}]: {self.message}"


class Logger:
    def __init__(self, graph: Graph, name: str) -> None:
        self._graph = graph
        self.name = name

    def _log(self, level: str, message: str) -> None:
        self._graph._emit_log(LogRecord(self._graph.clock.now(), self.name, level, str(message)))

    def debug(self, message: str) -> None:
        self._log("DEBUG", message)

    def info(self, message: str) -> None:
        self._log("INFO", message)

    def warning(self, message: str) -> None:
        self._log("WARN", message)

    warn = warning

    def error(self, message: str) -> None:
        self._log("ERROR", message)


@dataclass(frozen=True)
class Parameter:
    name: str
    value: Any


class Publisher:
    def __init__(self, graph: Graph, topic: str, msg_type: type, qos: QoSProfile, node: str) -> None:
        self._graph = graph
        self.topic_name = topic
        self.msg_type = msg_type
        self.type_name = type_name(msg_type)
        self.qos_profile = qos
        self._endpoint = Endpoint(node, qos)
        self._handle = PublisherHandle(topic, self.type_name, qos, node)
        graph.registry.add_endpoint(topic, msg_type, "publisher", self._endpoint)
        graph.transport.declare_publisher(self._handle)

    def publish(self, msg: Any) -> None:
        t = type(msg)
        if t is not self.msg_type and type_name(t) != self.type_name:
            raise GraphError(f"{self.topic_name}: expected {self.type_name}, got {type_name(t)}")
        self._graph.transport.publish(self._handle, msg)

    def get_subscription_count(self) -> int:
        return self._graph.transport.subscriber_count(self.topic_name)

    def destroy(self) -> None:
        self._graph.registry.remove_endpoint(self.topic_name, "publisher", self._endpoint)
        self._graph.transport.undeclare_publisher(self._handle)


class Subscription:
    def __init__(self, graph: Graph, topic: str, msg_type: type, callback: Callable[[Any], None],
                 qos: QoSProfile, node: Node) -> None:
        self.topic_name = topic
        self.msg_type = msg_type
        self.callback = callback
        self.node = node
        self.qos_profile = qos
        self._endpoint = Endpoint(node.get_name(), qos)
        graph.registry.add_endpoint(topic, msg_type, "subscription", self._endpoint)
        self._handle = SubscriberHandle(topic, type_name(msg_type), qos, callback, node=node.get_name())
        graph.transport.declare_subscriber(self._handle)

    def _destroy(self, graph: Graph) -> None:
        graph.registry.remove_endpoint(self.topic_name, "subscription", self._endpoint)
        graph.transport.undeclare_subscriber(self._handle)


class Service:
    def __init__(self, graph: Graph, name: str, srv_type: type, callback: Callable[[Any, Any], Any],
                 node: Node) -> None:
        self.srv_name = name
        self.srv_type = srv_type
        self.callback = callback
        self.node = node
        graph.registry.add_service(name, srv_type, node.get_name())
        self._handle = ServiceHandle(name, type_name(srv_type), self._handle_request, node.get_name())
        try:
            graph.transport.declare_service(self._handle)
        except GraphError:
            graph.registry.remove_service(name)
            raise

    def _handle_request(self, request: Any) -> Any:
        response = self.srv_type.Response()
        result = self.callback(request, response)
        return response if result is None else result

    def _destroy(self, graph: Graph) -> None:
        graph.registry.remove_service(self.srv_name)
        graph.transport.undeclare_service(self._handle)


class Client:
    def __init__(self, graph: Graph, name: str, srv_type: type, node: str = "") -> None:
        self._graph = graph
        self.srv_name = name
        self.srv_type = srv_type
        self.type_name = type_name(srv_type)
        graph.transport.declare_client(name, self.type_name, node)

    def service_is_ready(self) -> bool:
        return self._graph.transport.service_is_ready(self.srv_name)

    def wait_for_service(self, timeout_sec: float | None = None) -> bool:
        # In-process there is no discovery to wait for: a service exists or it does not.
        return self.service_is_ready()

    def call_async(self, request: Any) -> Future:
        """Send the request; the future completes at a later spin of the executor. In a task:
        ``response = yield client.call_async(request)``."""
        future = Future()
        self._graph.transport.send_request(self.srv_name, self.type_name, request, future)
        return future

    def call(self, request: Any) -> Any:
        """Blocking: only outside every callback (a test, a script before the run); inside one it raises."""
        future = self.call_async(request)
        self._graph.executor.deliver_until(future)
        return future.result()


class Node:
    """rclpy.node.Node's vocabulary over a :class:`Graph`."""

    def __init__(self, graph: Graph, node_name: str, namespace: str = "") -> None:
        self.graph = graph
        self._name = node_name
        self._namespace = namespace
        self._publishers: list[Publisher] = []
        self._subscriptions: list[Subscription] = []
        self._services: list[Service] = []
        self._timers: list[Timer] = []
        self._tasks: list[Task] = []
        self._logger = Logger(graph, node_name)
        graph.registry.add_node(node_name, self)

    def get_name(self) -> str:
        return self._name

    def get_namespace(self) -> str:
        return self._namespace or "/"

    def get_clock(self) -> ClockLike:
        return self.graph.clock

    def get_logger(self) -> Logger:
        return self._logger

    def resolve(self, name: str) -> str:
        return resolve_name(name, self._name, self._namespace)

    # ---- topics

    def create_publisher(self, msg_type: type, topic: str, qos_profile: QoSProfile | int = 10) -> Publisher:
        pub = Publisher(self.graph, self.resolve(topic), msg_type, as_qos(qos_profile), self._name)
        self._publishers.append(pub)
        return pub

    def destroy_publisher(self, pub: Publisher) -> None:
        pub.destroy()
        if pub in self._publishers:
            self._publishers.remove(pub)

    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None],
                            qos_profile: QoSProfile | int = 10) -> Subscription:
        sub = Subscription(self.graph, self.resolve(topic), msg_type, callback, as_qos(qos_profile), self)
        self._subscriptions.append(sub)
        return sub

    def destroy_subscription(self, sub: Subscription) -> None:
        sub._destroy(self.graph)
        if sub in self._subscriptions:
            self._subscriptions.remove(sub)

    def count_publishers(self, topic: str) -> int:
        return self.graph.transport.publisher_count(self.resolve(topic))

    def count_subscribers(self, topic: str) -> int:
        return self.graph.transport.subscriber_count(self.resolve(topic))

    # ---- services

    def create_service(self, srv_type: type, srv_name: str, callback: Callable[[Any, Any], Any]) -> Service:
        srv = Service(self.graph, self.resolve(srv_name), srv_type, callback, self)
        self._services.append(srv)
        return srv

    def destroy_service(self, srv: Service) -> None:
        srv._destroy(self.graph)
        if srv in self._services:
            self._services.remove(srv)

    def create_client(self, srv_type: type, srv_name: str) -> Client:
        return Client(self.graph, self.resolve(srv_name), srv_type, self._name)

    # ---- parameters

    def declare_parameter(self, name: str, value: Any = None) -> Parameter:
        return Parameter(name, self.graph.registry.declare_parameter(self._name, name, value))

    def get_parameter(self, name: str) -> Parameter:
        return Parameter(name, self.graph.registry.get_parameter(self._name, name))

    def set_parameters(self, parameters: list[Parameter]) -> None:
        for p in parameters:
            self.graph.registry.set_parameter(self._name, p.name, p.value)

    # ---- time

    def create_timer(self, timer_period_sec: float, callback: Callable[[], None]) -> Timer:
        timer = self.graph.executor.create_timer(timer_period_sec, callback, self)
        self._timers.append(timer)
        return timer

    def destroy_timer(self, timer: Timer) -> None:
        timer.cancel()
        if timer in self._timers:
            self._timers.remove(timer)

    def create_task(self, gen: Generator[TaskStep, Any, Any], name: str = "task") -> Task:
        task = self.graph.executor.create_task(gen, f"{self._name}.{name}")
        self._tasks = [t for t in self._tasks if not t.done]
        self._tasks.append(task)
        return task

    def destroy_node(self) -> None:
        for pub in list(self._publishers):
            self.destroy_publisher(pub)
        for sub in list(self._subscriptions):
            self.destroy_subscription(sub)
        for srv in list(self._services):
            self.destroy_service(srv)
        for timer in list(self._timers):
            self.destroy_timer(timer)
        for task in self._tasks:
            task.cancel()
        self._tasks.clear()
        self.graph.registry.remove_node(self._name)
