"""The graph: one registry, one executor and one transport, and the thread-safe way in.

:class:`Graph` is what bringup creates per run and nodes are built on. Its parts live in their own
modules: :mod:`armsight.graph.registry` (what exists), :mod:`armsight.graph.executor` (the clock, timers,
tasks), :mod:`armsight.graph.transport` (how data moves; in-process by default). Everything a node does
happens in the executor's thread; another thread (a web server, a network transport's receiver) goes
through ``call_soon_threadsafe``, ``publish_threadsafe`` or ``call_service_threadsafe``, which run at the
executor's next spin.

Logs are kept in a bounded buffer (the last ``LOG_KEEP`` records) with exact running counts per level.
"""

from __future__ import annotations

import concurrent.futures
from collections import Counter, deque
from collections.abc import Callable, Generator
from typing import Any

from armsight.graph.executor import ClockLike, Executor, Task, TaskStep
from armsight.graph.futures import Future, GraphError
from armsight.graph.node import LogRecord, Node
from armsight.graph.qos import QoSProfile, as_qos
from armsight.graph.registry import Endpoint, Registry, resolve_name, type_name
from armsight.graph.transport import InProcessTransport, PublisherHandle, Transport
from armsight.graph.wire_form import log_message

LOG_KEEP = 2000
ROSOUT = "/rosout"  # rcl_interfaces/msg/Log, every node's log records


class Graph:
    """The topics, services, timers, tasks and clock that nodes share. One per run."""

    def __init__(self, clock: ClockLike | None = None,
                 log_sink: Callable[[LogRecord], None] | None = None,
                 transport: Transport | None = None, log_keep: int = LOG_KEEP) -> None:
        self.executor = Executor(clock)
        self.registry = Registry()
        self.transport: Transport = transport if transport is not None else InProcessTransport()
        self.transport.open(self.executor.post)
        self.executor.work = self.transport
        self.log_sink = log_sink
        self.log: deque[LogRecord] = deque(maxlen=log_keep)
        self.log_counts: Counter[str] = Counter()  # every record ever emitted, per level
        self._publishers: dict[str, PublisherHandle] = {}  # the graph's own, for publish_threadsafe

    @property
    def clock(self) -> ClockLike:
        return self.executor.clock

    @property
    def shutdown_reason(self) -> str:
        return self.executor.shutdown_reason

    # ------------------------------------------------------------------ nodes, topics, services

    def create_node(self, node_name: str, namespace: str = "") -> Node:
        return Node(self, node_name, namespace)

    def get_node(self, name: str) -> Any:
        try:
            return self.registry.nodes[name]
        except KeyError:
            raise GraphError(f"no node named {name!r}") from None

    def node_names(self) -> list[str]:
        return list(self.registry.nodes)

    def topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        return self.registry.topic_names_and_types()

    def service_names(self) -> list[str]:
        return sorted(self.registry.services)

    def describe(self) -> dict[str, Any]:
        return self.registry.describe()

    def count_subscribers(self, topic: str) -> int:
        return self.transport.subscriber_count(resolve_name(topic))

    def count_publishers(self, topic: str) -> int:
        return self.transport.publisher_count(resolve_name(topic))

    def publish(self, topic: str, msg: Any, qos_profile: QoSProfile | int = 10) -> None:
        """Publish on ``topic`` as the graph itself (no node): the topic's type must match ``msg``'s."""
        name = resolve_name(topic)
        handle = self._publishers.get(name)
        if handle is None:
            entry = self.registry.add_endpoint(name, type(msg), "publisher", Endpoint("", as_qos(qos_profile)))
            handle = self._publishers[name] = PublisherHandle(name, entry.type_name, as_qos(qos_profile))
            self.transport.declare_publisher(handle)
        if type_name(type(msg)) != handle.type_name:
            raise GraphError(f"{name}: expected {handle.type_name}, got {type_name(type(msg))}")
        self.transport.publish(handle, msg)

    def call_service_async(self, name: str, request: Any) -> Future:
        """A call as the graph itself: the request's class is nested in its service type (``X.Request``),
        which names the service type."""
        srv = self.registry.services.get(resolve_name(name))
        if srv is None:
            future = Future()
            future.set_exception(GraphError(f"no service {name}"))
            return future
        future = Future()
        self.transport.send_request(srv.name, srv.type_name, request, future)
        return future

    def call_service(self, name: str, request: Any) -> Any:
        """Blocking: outside every callback only (tests, a script before the run)."""
        future = self.call_service_async(name, request)
        if not future.done():
            self.executor.deliver_until(future)
        return future.result()

    # ------------------------------------------------------------------ from other threads

    def call_soon_threadsafe(self, fn: Callable[[], Any]) -> concurrent.futures.Future:
        """From any thread: ``fn()`` runs in the executor's thread at its next spin (where it may read any
        state or call anything a callback may); the returned future gets its result."""
        return self.executor.call_soon_threadsafe(fn)

    def publish_threadsafe(self, topic: str, msg: Any) -> concurrent.futures.Future:
        return self.call_soon_threadsafe(lambda: self.publish(topic, msg))

    def call_service_threadsafe(self, name: str, request: Any) -> concurrent.futures.Future:
        """From any thread: the call is sent at the executor's next spin; the returned future completes
        with the response (or what the service raised) once it arrives."""
        outer: concurrent.futures.Future = concurrent.futures.Future()

        def send() -> None:
            inner = self.call_service_async(name, request)

            def done(f: Future) -> None:
                if not outer.set_running_or_notify_cancel():
                    return
                if f.exception() is not None:
                    outer.set_exception(f.exception())  # type: ignore[arg-type]
                else:
                    outer.set_result(f.result())

            inner.add_done_callback(done)

        sent = self.call_soon_threadsafe(send)
        sent.add_done_callback(lambda f: outer.set_exception(f.exception())  # type: ignore[arg-type]
                               if f.exception() is not None and not outer.done() else None)
        return outer

    # ------------------------------------------------------------------ time

    def create_task(self, gen: Generator[TaskStep, Any, Any], name: str = "task") -> Task:
        return self.executor.create_task(gen, name)

    def next_due(self) -> float | None:
        return self.executor.next_due()

    def spin_once(self, now: float | None = None) -> int:
        return self.executor.spin_once(now)

    def run(self, until: float, advance: Callable[[float], None] | None = None,
            should_stop: Callable[[], bool] | None = None) -> None:
        self.executor.run(until, advance, should_stop)

    # ------------------------------------------------------------------ lifecycle and logs

    def ok(self) -> bool:
        return self.executor.ok()

    def shutdown(self, reason: str = "") -> None:
        self.executor.shutdown(reason)

    def close(self) -> None:
        """The run is over: every node is destroyed (its endpoints leave the registry and the transport),
        calls from other threads still waiting fail, timers and tasks are dropped and the transport lets
        go. What the nodes hold is then freed as soon as nothing else refers to it, not at the garbage
        collector's next pass (an evaluation runs scene after scene in one process)."""
        for node in list(self.registry.nodes.values()):
            node.destroy_node()
        self.executor.close()
        self.transport.close()
        self._publishers.clear()

    def _emit_log(self, record: LogRecord) -> None:
        self.log.append(record)
        self.log_counts[record.level] += 1
        if self.log_sink is not None:
            self.log_sink(record)
        # /rosout as rcl does it; built only when someone listens (a recorder, a remote console).
        if self.transport.subscriber_count(ROSOUT) > 0:
            self.publish(ROSOUT, log_message(record), QoSProfile(depth=1000))
