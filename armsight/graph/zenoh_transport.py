"""The graph over Zenoh, speaking rmw_zenoh: its topics and services reach other processes and ROS 2 nodes.

:class:`ZenohTransport` is a :class:`~armsight.graph.transport.Transport`. Between this process's own
endpoints it delivers as the in-process transport does (at once, in order, deterministic); what crosses the
process boundary goes through a :class:`~armsight.transport.zenoh.session.ZenohSession`:

- every graph node that declares something becomes an rmw_zenoh node with the same name (its NN token), and
  each publisher, subscription, service and client its entity with a liveliness token, so ``armsight topic
  list`` and ``ros2 topic list`` see them;
- a publisher serialises a message (CDR, :mod:`armsight.wire`) only when a subscriber in another process
  matches; a subscription gets what others publish as :mod:`armsight.wire` messages, at the executor's next
  spin, keeping its QoS depth (a camera subscription keeps the latest frame only);
- a service answers requests from elsewhere in the executor's thread; a client calls a service of this
  process in process, any other over Zenoh (the future completes at a spin after the reply came).

Zenoh's entities are declared ``remote_only``: this session's own traffic never comes back as a second copy.
Zenoh's threads only queue and wake (``add_arrival_listener``); every callback runs in the executor's thread.
"""

from __future__ import annotations

import dataclasses
import threading
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future as ThreadFuture
from typing import Any

from armsight.graph.futures import Future, GraphError
from armsight.graph.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from armsight.graph.transport import (
    InProcessTransport,
    PublisherHandle,
    ServiceHandle,
    SubscriberHandle,
    Transport,
)
from armsight.transport.zenoh import qos as zq
from armsight.transport.zenoh.liveliness import EndpointInfo, EntityKind, NodeInfo
from armsight.transport.zenoh.session import (
    ServiceResponse,
    ZenohClient,
    ZenohNode,
    ZenohPublisher,
    ZenohService,
    ZenohSession,
    ZenohSubscription,
)

GRAPH_NODE = "armsight_graph"  # what the graph publishes as itself (no node) is announced under this name
DEFAULT_SERVICE_TIMEOUT_S = 10.0


def zenoh_qos(qos: QoSProfile) -> zq.QoSProfile:
    """The graph's QoS in rmw's terms (what the liveliness token says and the Zenoh entity does)."""
    return zq.QoSProfile(
        reliability=zq.Reliability.BEST_EFFORT if qos.reliability is ReliabilityPolicy.BEST_EFFORT
        else zq.Reliability.RELIABLE,
        durability=zq.Durability.TRANSIENT_LOCAL if qos.durability is DurabilityPolicy.TRANSIENT_LOCAL
        else zq.Durability.VOLATILE,
        history=zq.History.KEEP_ALL if qos.history is HistoryPolicy.KEEP_ALL else zq.History.KEEP_LAST,
        depth=max(1, int(qos.depth)))


def wire_form(msg: Any, type_name: str) -> Any:
    """``msg`` as its :mod:`armsight.wire` class: a wire message as it is (every graph message is one),
    anything else (a service's handler answering with a plain object) field by field into the wire class
    of ``type_name``."""
    from armsight.wire import Message, message_class

    if isinstance(msg, Message):
        return msg
    cls = message_class(type_name)
    values = {f.name: getattr(msg, f.name) for f in dataclasses.fields(cls) if hasattr(msg, f.name)}
    return cls(**values)


def _wire_type_known(type_name: str, service: bool) -> bool:
    from armsight.wire import message_names, service_names

    return type_name in (service_names() if service else message_names())


def _type_hash(type_name: str) -> str:
    from armsight.wire import type_hash

    return type_hash(type_name)


class ZenohTransport(Transport):
    """See the module docstring. ``session`` is opened by the caller and closed by :meth:`close`."""

    def __init__(self, session: ZenohSession, service_timeout: float = DEFAULT_SERVICE_TIMEOUT_S) -> None:
        self.session = session
        self.service_timeout = float(service_timeout)
        self._local = InProcessTransport()
        self._post: Callable[[Callable[[], None]], None] | None = None
        self._nodes: dict[str, ZenohNode] = {}
        self._zpubs: dict[PublisherHandle, ZenohPublisher] = {}
        self._zsubs: dict[SubscriberHandle, ZenohSubscription] = {}
        self._zservices: dict[int, tuple[ServiceHandle, ZenohService]] = {}  # by id(handle)
        self._zclients: dict[tuple[str, str], ZenohClient] = {}
        self._lock = threading.Lock()
        self._ready_subs: dict[int, tuple[SubscriberHandle, ZenohSubscription]] = {}
        self._ready_services: dict[int, tuple[ServiceHandle, ZenohService]] = {}
        self._replies: deque[Callable[[], None]] = deque()
        self._listeners: list[Callable[[], None]] = []
        self._watchers: list[tuple[str, Callable[[str, bool], None]]] = []
        self._graph_watch = None
        self._closed = False
        # A transient-local subscription's history query reaches this session's own publishers' caches too
        # (Locality does not filter it): samples from our own GIDs were delivered in process already.
        self._own_gids: set[bytes] = set()

    # ---- set-up

    def open(self, post: Callable[[Callable[[], None]], None]) -> None:
        self._post = post
        self._local.open(post)

    def add_arrival_listener(self, fn: Callable[[], None]) -> None:
        """``fn()`` is called (on a Zenoh thread) whenever something arrives for the executor: a clock
        that waits for another process can stop waiting then."""
        self._listeners.append(fn)

    def _wake(self) -> None:
        for fn in self._listeners:
            fn()

    def _node(self, name: str) -> ZenohNode:
        name = name or GRAPH_NODE
        node = self._nodes.get(name)
        if node is None:
            node = self._nodes[name] = self.session.create_node(name)
        return node

    # ---- topics

    def declare_publisher(self, pub: PublisherHandle) -> None:
        self._local.declare_publisher(pub)
        if not _wire_type_known(pub.type_name, service=False):
            return  # a class with no ROS 2 form stays in this process
        zpub = self._zpubs[pub] = self._node(pub.node).create_publisher(
            pub.topic, pub.type_name, _type_hash(pub.type_name), zenoh_qos(pub.qos), remote_only=True)
        self._own_gids.add(zpub.gid)

    def undeclare_publisher(self, pub: PublisherHandle) -> None:
        self._local.undeclare_publisher(pub)
        zpub = self._zpubs.pop(pub, None)
        if zpub is not None:
            self._own_gids.discard(zpub.gid)
            zpub.close()

    def declare_subscriber(self, sub: SubscriberHandle) -> None:
        self._local.declare_subscriber(sub)
        if not _wire_type_known(sub.type_name, service=False):
            return
        key = id(sub)

        def arrived() -> None:
            with self._lock:
                if self._closed or zsub is None:
                    return
                self._ready_subs[key] = (sub, zsub)
            self._wake()

        zsub: ZenohSubscription | None = None
        zsub = self._node(sub.node).create_subscription(
            sub.topic, sub.type_name, _type_hash(sub.type_name), zenoh_qos(sub.qos), arrived, remote_only=True)
        self._zsubs[sub] = zsub
        if zsub.stats().pending:
            arrived()  # a transient-local history that came back before the listener could say so

    def undeclare_subscriber(self, sub: SubscriberHandle) -> None:
        self._local.undeclare_subscriber(sub)
        zsub = self._zsubs.pop(sub, None)
        if zsub is not None:
            zsub.set_listener(None)
            zsub.close()
            with self._lock:
                self._ready_subs.pop(id(sub), None)

    def publish(self, pub: PublisherHandle, msg: Any) -> None:
        self._local.publish(pub, msg)
        zpub = self._zpubs.get(pub)
        if zpub is not None and (zpub.transient_local or zpub.has_subscribers()):
            from armsight.wire import serialize

            zpub.publish(serialize(wire_form(msg, pub.type_name)))

    def subscriber_count(self, topic: str) -> int:
        remote = any(z.has_subscribers() for p, z in self._zpubs.items() if p.topic == topic and not z.transient_local)
        return self._local.subscriber_count(topic) + (1 if remote else 0)

    def publisher_count(self, topic: str) -> int:
        return self._local.publisher_count(topic) + len(self._remote_endpoints(topic, EntityKind.PUBLISHER))

    def _remote_endpoints(self, topic: str, kind: EntityKind) -> list[EndpointInfo]:
        view = self._watch().snapshot()
        return [e for e in view.endpoints_of(topic, kind) if e.node.zid != self.session.zid]

    # ---- services

    def declare_service(self, srv: ServiceHandle) -> None:
        self._local.declare_service(srv)
        if not _wire_type_known(srv.type_name, service=True):
            return
        key = id(srv)

        def arrived() -> None:
            with self._lock:
                if self._closed:
                    return
                entry = self._zservices.get(key)
                if entry is None:
                    return
                self._ready_services[key] = entry
            self._wake()

        zsrv = self._node(srv.node).create_service(srv.name, srv.type_name, _type_hash(srv.type_name),
                                                   listener=arrived, remote_only=True)
        with self._lock:
            self._zservices[key] = (srv, zsrv)
        if zsrv.stats().pending:
            arrived()

    def undeclare_service(self, srv: ServiceHandle) -> None:
        self._local.undeclare_service(srv)
        with self._lock:
            entry = self._zservices.pop(id(srv), None)
            self._ready_services.pop(id(srv), None)
        if entry is not None:
            entry[1].set_listener(None)
            entry[1].close()

    def declare_client(self, name: str, type_name: str, node: str = "") -> None:
        self._client(name, type_name, node)

    def _client(self, name: str, type_name: str, node: str = "") -> ZenohClient | None:
        if not _wire_type_known(type_name, service=True):
            return None
        client = self._zclients.get((name, type_name))
        if client is None:
            client = self._zclients[(name, type_name)] = self._node(node).create_client(
                name, type_name, _type_hash(type_name), timeout=self.service_timeout, remote_only=True)
        return client

    def service_is_ready(self, name: str) -> bool:
        if self._local.service_is_ready(name):
            return True
        return any(c.service_is_ready() for (n, _), c in self._zclients.items() if n == name)

    def send_request(self, name: str, type_name: str, request: Any, future: Future) -> None:
        if self._local.service_is_ready(name):
            self._local.send_request(name, type_name, request, future)
            return
        client = self._client(name, type_name)
        if client is None:
            self._local.send_request(name, type_name, request, future)  # fails there: no such service
            return
        from armsight.wire import serialize, service_class

        srv_cls = service_class(type_name)
        payload = serialize(wire_form(request, srv_cls.Request.TYPE_NAME))
        reply = client.call_async(payload)

        def settle(done: ThreadFuture) -> None:
            def complete() -> None:
                if future.done():  # cancelled meanwhile
                    return
                exc = done.exception()
                if exc is not None:
                    future.set_exception(GraphError(str(exc)))
                    return
                from armsight.wire import deserialize

                answer: ServiceResponse = done.result()
                try:
                    future.set_result(deserialize(answer.payload, srv_cls.Response.TYPE_NAME))
                except Exception as err:  # noqa: BLE001 - a peer's bad bytes fail this call, not the graph
                    future.set_exception(GraphError(f"{name}: unreadable response: {err}"))

            with self._lock:
                if self._closed:
                    return
                self._replies.append(complete)
            self._wake()

        reply.add_done_callback(settle)

    # ---- the executor's side

    def has_work(self) -> bool:
        if self._local.has_work():
            return True
        with self._lock:
            return bool(self._ready_subs or self._ready_services or self._replies)

    def deliver(self) -> int:
        from armsight.wire import deserialize, serialize

        n = self._local.deliver()
        with self._lock:
            subs, self._ready_subs = list(self._ready_subs.values()), {}
            services, self._ready_services = list(self._ready_services.values()), {}
            replies, self._replies = list(self._replies), deque()
        for handle, zsub in subs:
            while handle.active and (got := zsub.take()) is not None:
                if got.attachment.gid in self._own_gids:
                    continue
                try:
                    msg = deserialize(got.payload, handle.type_name)
                except Exception:  # noqa: BLE001 - a peer's bad bytes are dropped, as rmw_zenoh does
                    continue
                handle.deliver(msg)
                n += 1
        for handle, zsrv in services:
            from armsight.wire import service_class

            srv_cls = service_class(handle.type_name)
            while (req := zsrv.take_request()) is not None:
                try:
                    request = deserialize(req.payload, srv_cls.Request.TYPE_NAME)
                    response = handle.handle(request)
                    req.respond(serialize(wire_form(response, srv_cls.Response.TYPE_NAME)))
                except Exception as exc:  # noqa: BLE001 - the caller is told, the graph goes on
                    req.fail(f"{handle.name}: {exc}")
                n += 1
        for complete in replies:
            complete()
            n += 1
        return n

    # ---- other processes coming and going

    def _watch(self):
        if self._graph_watch is None:
            self._graph_watch = self.session.watch_graph(self._on_graph_change)
        return self._graph_watch

    def watch_remote_publishers(self, topic: str, on_change: Callable[[str, bool], None]) -> None:
        self._watchers.append((topic, on_change))
        self._watch()

    def _on_graph_change(self, info: NodeInfo | EndpointInfo, alive: bool) -> None:
        if not isinstance(info, EndpointInfo) or info.kind is not EntityKind.PUBLISHER:
            return
        if info.node.zid == self.session.zid or self._post is None:
            return
        for topic, fn in list(self._watchers):
            if info.name == topic:
                who = f"{info.node.fully_qualified_name} (Zenoh session {info.node.zid})"
                with self._lock:
                    if self._closed:
                        return
                    # Into the executor's thread, through the reply queue that has_work already watches.
                    self._replies.append(lambda fn=fn, who=who, alive=alive: fn(who, alive))
                self._wake()

    def close(self) -> None:
        with self._lock:
            self._closed = True
            self._ready_subs.clear()
            self._ready_services.clear()
            self._replies.clear()
        self._local.close()
        for zsub in self._zsubs.values():
            zsub.set_listener(None)
        self._zpubs.clear()
        self._zsubs.clear()
        self._zservices.clear()
        self._zclients.clear()
        self._nodes.clear()
        self.session.close()
