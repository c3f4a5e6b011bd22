"""The transport beneath the graph: what carries messages and service calls between endpoints.

:class:`Transport` is the interface a network transport (Zenoh) implements; :class:`InProcessTransport`
is the default, everything in one process and deterministic. The registry says what exists and the
executor runs callbacks; the transport only moves data:

- topics: ``declare_publisher`` / ``declare_subscriber`` (with the endpoint's QoS), ``publish``. What
  arrives for a subscriber is handed to its ``deliver`` callable in the executor's thread.
- services: ``declare_service`` (with the handler that turns a request into a response),
  ``declare_client``, ``send_request(name, type_name, request, future)``: the request travels, the
  service answers, and the future is completed at a later spin of the executor, never inside the call.
- ``has_work`` / ``deliver``: the executor asks at every spin and lets the transport hand over what has
  arrived (in the executor's thread: a network transport queues what its own threads receive).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from armsight.graph.futures import Future, GraphError
from armsight.graph.qos import DurabilityPolicy, QoSProfile


@dataclass(eq=False)
class SubscriberHandle:
    topic: str
    type_name: str
    qos: QoSProfile
    deliver: Callable[[Any], None]
    active: bool = True
    node: str = ""  # the node it belongs to ("" for the graph itself): a network transport announces it


@dataclass(eq=False)
class PublisherHandle:
    topic: str
    type_name: str
    qos: QoSProfile
    node: str = ""


@dataclass(eq=False)
class ServiceHandle:
    name: str
    type_name: str
    handle: Callable[[Any], Any]  # request -> response (raises to fail the call)
    node: str = ""


class Transport(ABC):
    """Moves messages and service calls; see the module docstring."""

    def open(self, post: Callable[[Callable[[], None]], None]) -> None:
        """Called once by the graph: ``post(fn)`` runs ``fn`` in the executor's thread at its next spin."""
        self._post = post

    @abstractmethod
    def declare_publisher(self, pub: PublisherHandle) -> None: ...

    @abstractmethod
    def undeclare_publisher(self, pub: PublisherHandle) -> None: ...

    @abstractmethod
    def declare_subscriber(self, sub: SubscriberHandle) -> None: ...

    @abstractmethod
    def undeclare_subscriber(self, sub: SubscriberHandle) -> None: ...

    @abstractmethod
    def publish(self, pub: PublisherHandle, msg: Any) -> None: ...

    @abstractmethod
    def subscriber_count(self, topic: str) -> int: ...

    @abstractmethod
    def publisher_count(self, topic: str) -> int: ...

    @abstractmethod
    def declare_service(self, srv: ServiceHandle) -> None: ...

    @abstractmethod
    def undeclare_service(self, srv: ServiceHandle) -> None: ...

    @abstractmethod
    def declare_client(self, name: str, type_name: str, node: str = "") -> None:
        """A client of ``name`` exists (a network transport announces it)."""

    @abstractmethod
    def service_is_ready(self, name: str) -> bool: ...

    @abstractmethod
    def send_request(self, name: str, type_name: str, request: Any, future: Future) -> None: ...

    @abstractmethod
    def has_work(self) -> bool: ...

    @abstractmethod
    def deliver(self) -> int: ...

    @abstractmethod
    def close(self) -> None:
        """Release what the transport holds (sessions, sockets)."""

    def watch_remote_publishers(self, topic: str, on_change: Callable[[str, bool], None]) -> None:
        """``on_change(who, alive)`` runs in the executor's thread when a publisher of ``topic`` in another
        process appears or goes (``who`` says which node, where). In one process nothing is remote: never."""
        return None


class InProcessTransport(Transport):
    """Everything in one process. ``publish`` hands the message to every subscriber of its topic in
    subscription order, at once; a message published from inside a delivery is queued and delivered once
    the current one is over, so every subscriber sees messages in publish order and callbacks never nest.
    A service request waits for the executor's next spin, where the service runs and the future completes.
    """

    def __init__(self) -> None:
        self._post: Callable[[Callable[[], None]], None] | None = None
        self._subs: dict[str, list[SubscriberHandle]] = {}
        self._pubs: dict[str, list[PublisherHandle]] = {}
        self._latched: dict[str, deque[Any]] = {}  # TRANSIENT_LOCAL topics: their last messages
        self._services: dict[str, ServiceHandle] = {}
        self._queue: deque[tuple[list[SubscriberHandle], Any]] = deque()
        self._delivering = False
        self._requests: deque[tuple[str, str, Any, Future]] = deque()

    # ---- topics

    def declare_publisher(self, pub: PublisherHandle) -> None:
        self._pubs.setdefault(pub.topic, []).append(pub)
        if pub.qos.durability is DurabilityPolicy.TRANSIENT_LOCAL:
            kept = self._latched.get(pub.topic)
            if kept is None or kept.maxlen != max(1, pub.qos.depth):
                self._latched[pub.topic] = deque(kept or (), maxlen=max(1, pub.qos.depth))

    def undeclare_publisher(self, pub: PublisherHandle) -> None:
        pubs = self._pubs.get(pub.topic, [])
        if pub in pubs:
            pubs.remove(pub)

    def declare_subscriber(self, sub: SubscriberHandle) -> None:
        self._subs.setdefault(sub.topic, []).append(sub)
        kept = self._latched.get(sub.topic)
        if kept and sub.qos.durability is DurabilityPolicy.TRANSIENT_LOCAL:
            # A late joiner gets the kept messages at the next spin, as it would over a network.
            backlog = list(kept)

            def catch_up() -> None:
                for msg in backlog:
                    if sub.active:
                        self._hand_over([sub], msg)

            assert self._post is not None, "the transport was not opened"
            self._post(catch_up)

    def undeclare_subscriber(self, sub: SubscriberHandle) -> None:
        sub.active = False
        subs = self._subs.get(sub.topic, [])
        if sub in subs:
            subs.remove(sub)

    def subscriber_count(self, topic: str) -> int:
        return len(self._subs.get(topic, ()))

    def publisher_count(self, topic: str) -> int:
        return len(self._pubs.get(topic, ()))

    def publish(self, pub: PublisherHandle, msg: Any) -> None:
        kept = self._latched.get(pub.topic)
        if kept is not None and pub.qos.durability is DurabilityPolicy.TRANSIENT_LOCAL:
            kept.append(msg)
        subs = self._subs.get(pub.topic)
        if subs:
            # A copy: a callback may subscribe or unsubscribe while we deliver.
            self._hand_over(list(subs), msg)

    def _hand_over(self, subs: list[SubscriberHandle], msg: Any) -> None:
        self._queue.append((subs, msg))
        if self._delivering:
            return
        self._delivering = True
        try:
            while self._queue:
                targets, m = self._queue.popleft()
                for sub in targets:
                    if sub.active:
                        sub.deliver(m)
        finally:
            self._delivering = False
            self._queue.clear()

    # ---- services

    def declare_service(self, srv: ServiceHandle) -> None:
        if srv.name in self._services:
            raise GraphError(f"service {srv.name} already exists")
        self._services[srv.name] = srv

    def undeclare_service(self, srv: ServiceHandle) -> None:
        if self._services.get(srv.name) is srv:
            del self._services[srv.name]

    def declare_client(self, name: str, type_name: str, node: str = "") -> None:
        pass  # nothing to announce in one process

    def service_is_ready(self, name: str) -> bool:
        return name in self._services

    def send_request(self, name: str, type_name: str, request: Any, future: Future) -> None:
        self._requests.append((name, type_name, request, future))

    def has_work(self) -> bool:
        return bool(self._requests)

    def deliver(self) -> int:
        """Serve the requests sent so far (not those their services send meanwhile: those wait for the
        next spin) and complete their futures."""
        n = len(self._requests)
        for _ in range(n):
            name, tname, request, future = self._requests.popleft()
            srv = self._services.get(name)
            if future.done():  # cancelled while it travelled
                continue
            if srv is None:
                future.set_exception(GraphError(f"no service {name}"))
            elif srv.type_name != tname:
                future.set_exception(GraphError(f"service {name} is a {srv.type_name}, not a {tname}"))
            else:
                try:
                    response = srv.handle(request)
                except Exception as exc:
                    future.set_exception(exc)
                else:
                    future.set_result(response)
        return n

    def close(self) -> None:
        for _, _, _, future in self._requests:
            future.set_exception(GraphError("the graph closed before the service answered"))
        self._requests.clear()
        self._subs.clear()
        self._pubs.clear()
        self._latched.clear()
        self._services.clear()
