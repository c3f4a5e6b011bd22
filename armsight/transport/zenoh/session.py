"""A Zenoh session that speaks rmw_zenoh: nodes, publishers, subscriptions, service servers and clients.

This is what the graph's Zenoh transport wraps. Payloads are opaque CDR bytes here; a type is given by its
ROS name and RIHS01 hash as strings (the graph and the wire package know the messages). Each entity holds a
liveliness token while it exists, so ROS 2 tools see it.

Threads: Zenoh calls back on its own threads. Nothing here runs user code on them: a subscription or a
service queues what arrives (a subscription keeps its QoS depth and drops the oldest, so a slow reader
never grows a queue) and calls its ``listener`` with no arguments, which must only wake whoever drains the
queue with ``take``; a client's call returns a :class:`concurrent.futures.Future`.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field

import zenoh
import zenoh.ext as zenoh_ext

from armsight.errors import ArmsightError
from armsight.transport.zenoh import names
from armsight.transport.zenoh.attachment import Attachment
from armsight.transport.zenoh.config import SessionSettings, open_zenoh
from armsight.transport.zenoh.discovery import GraphView
from armsight.transport.zenoh.errors import WireFormatError
from armsight.transport.zenoh.ids import EntityIds, gid_for
from armsight.transport.zenoh.liveliness import (
    EndpointInfo,
    EntityKind,
    NodeInfo,
    liveliness_selector,
)
from armsight.transport.zenoh.qos import (
    RELIABLE_QOS,
    RMW_ZENOH_DEFAULT,
    SERVICE_QOS,
    Durability,
    History,
    QoSProfile,
)

CDR = zenoh.Encoding.APPLICATION_CDR
DEFAULT_SERVICE_TIMEOUT_S = 10.0
Listener = Callable[[], None]


class ServiceError(ArmsightError):
    """A service call that got no usable reply: a timeout, an error reply, or no server at all."""


@dataclass(frozen=True)
class ReceivedMessage:
    """One sample as it arrived: the CDR bytes, the publisher's attachment, when it came (wall clock, ns)."""

    payload: bytes
    attachment: Attachment
    key_expr: str
    received_ns: int


def _queue_len(qos: QoSProfile) -> int | None:
    if qos.history == History.KEEP_ALL:
        return None
    return qos.depth or RMW_ZENOH_DEFAULT.depth  # depth 0 means rmw_zenoh's default


def _locality(remote_only: bool) -> zenoh.Locality:
    return zenoh.Locality.REMOTE if remote_only else zenoh.Locality.ANY


def _attachment_of(obj) -> Attachment | None:
    raw = obj.attachment
    if raw is None:
        return None
    try:
        return Attachment.decode(raw.to_bytes())
    except WireFormatError:
        return None


class _Entity:
    """What every publisher, subscription, server and client has: its token, key and GID.

    A subclass declares its Zenoh entity first and then calls ``_announce``, so that a peer that sees the
    token can use the entity; ``close`` withdraws the token first.
    """

    def __init__(self, node: ZenohNode, kind: EntityKind, name: str, ros_type: str, type_hash: str,
                 qos: QoSProfile) -> None:
        session = node.session
        self.session = session
        self.info = EndpointInfo(node.info, session._ids.next(), kind,
                                 names.check_full_name(name, "service" if kind.is_service else "topic"),
                                 ros_type, names.wire_type_hash(type_hash, session.distro), qos)
        self.key_expr = names.key_expr(session.domain_id, name, ros_type, type_hash, session.distro)
        self.gid = gid_for(self.info.token_key())
        self._node = node
        self._token = None
        self._closed = False

    def _announce(self) -> None:
        self._token = self.session._z.liveliness().declare_token(self.info.token_key())
        self._node._entities.append(self)

    @property
    def name(self) -> str:
        return self.info.name

    def _undeclare(self) -> None:
        pass

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self._token is not None:
            self._token.undeclare()
        self._undeclare()


SHM_MIN_BYTES = 64 * 1024  # smaller payloads gain nothing from shared memory
SHM_POOL_BYTES = 16 * 1024 * 1024  # 17 camera frames of 640x480 bgr8 in flight; more fall back to a copy


class _SharedMemory:
    """Large payloads go out in Zenoh shared memory, one copy in (``bench transport``: a 640x480 image's
    latency p50 2.3 -> about 1.5 ms).

    Zenoh moves a large sample through shared memory to a peer on the same machine anyway (its transport
    optimisation, on by default), but from a ``bytes``/``bytearray`` it first copies the payload into a fresh
    heap buffer, then into shared memory: two copies and some 420 fresh pages (page faults) per camera frame
    in the sending process. A chunk of the session's own pool is one copy, and its pages stay mapped. Peers
    on another machine, or without shared memory, get the same bytes as ever (Zenoh sends the chunk's
    contents). When the pool is full, or this Zenoh build has no shared memory, the plain copy is used.
    """

    def __init__(self, pool_bytes: int = SHM_POOL_BYTES) -> None:
        self.pool_bytes = pool_bytes
        self._provider = None
        self._usable = True
        self._lock = threading.Lock()
        self.shared = self.copied = 0  # large payloads sent from the pool, and past it (pool full)

    def _pool(self):
        with self._lock:
            if self._provider is None and self._usable:
                try:
                    import zenoh.shm as shm

                    self._provider = (shm, shm.ShmProvider.default_backend(self.pool_bytes))
                except (ImportError, AttributeError, zenoh.ZError):  # no shared memory here (e.g. no /dev/shm)
                    self._usable = False
            return self._provider

    def copy_of(self, payload) -> zenoh.ZBytes | None:
        if len(payload) < SHM_MIN_BYTES or not isinstance(payload, bytes | bytearray):
            return None
        pool = self._pool()
        if pool is None:
            return None
        shm, provider = pool
        try:
            chunk = provider.alloc(len(payload), shm.GarbageCollect())
        except zenoh.ZError:
            self.copied += 1  # the pool is full (every chunk still held by a reader) or too small
            return None
        chunk[:] = payload
        self.shared += 1
        return zenoh.ZBytes(chunk)


class ZenohPublisher(_Entity):
    """Puts CDR bytes with the attachment; sequence numbers count from 0."""

    def __init__(self, node: ZenohNode, topic: str, ros_type: str, type_hash: str, qos: QoSProfile,
                 remote_only: bool = False) -> None:
        super().__init__(node, EntityKind.PUBLISHER, topic, ros_type, type_hash, qos)
        # Best effort drops under congestion (the latest frame matters); reliable blocks rather than lose.
        options = dict(
            encoding=CDR, allowed_destination=_locality(remote_only),
            reliability=zenoh.Reliability.BEST_EFFORT if qos.best_effort else zenoh.Reliability.RELIABLE,
            congestion_control=zenoh.CongestionControl.DROP if qos.best_effort else zenoh.CongestionControl.BLOCK)
        self.transient_local = qos.durability == Durability.TRANSIENT_LOCAL
        if self.transient_local:
            # Late joiners get the last ``depth`` samples, attachments included, from the publisher's cache.
            self._pub = zenoh_ext.declare_advanced_publisher(
                self.session._z, self.key_expr, cache=zenoh_ext.CacheConfig(_queue_len(qos) or 1),
                publisher_detection=True, **options)
        else:
            self._pub = self.session._z.declare_publisher(self.key_expr, **options)
        self._seq = 0
        self._lock = threading.Lock()
        self._announce()

    def has_subscribers(self) -> bool:
        """Whether any subscriber matches now (Zenoh's matching status; remote ones appear after discovery).

        A transient-local publisher cannot tell (Zenoh's advanced publisher has no matching status), and a
        late subscriber gets its cache anyway: it answers from the graph's tokens instead.
        """
        if self.transient_local:
            return bool(self.session.graph(timeout=1.0).endpoints_of(self.name, EntityKind.SUBSCRIPTION))
        return self._pub.matching_status.matching

    def publish(self, payload: bytes) -> Attachment:
        with self._lock:
            attachment = Attachment(self._seq, self.session.now_ns(), self.gid)
            self._seq += 1
            shared = self.session._shared_memory.copy_of(payload)
            self._pub.put(payload if shared is None else shared, attachment=attachment.encode())
        return attachment

    def _undeclare(self) -> None:
        self._pub.undeclare()


@dataclass(frozen=True)
class QueueStats:
    """What a subscription or server has seen, read at one instant."""

    received: int  # arrived with a valid attachment
    dropped: int  # pushed out of the queue by newer ones (keep last)
    rejected: int  # arrived without a valid rmw_zenoh attachment, and dropped
    pending: int  # waiting to be taken


class _Queue:
    """A bounded queue filled on Zenoh's threads, drained by ``take``; the oldest goes when it is full."""

    def __init__(self, maxlen: int | None, listener: Listener | None) -> None:
        self._items: collections.deque = collections.deque(maxlen=maxlen)
        self._lock = threading.Lock()
        self.listener = listener
        self._received = self._dropped = self._rejected = 0

    def push(self, item) -> None:
        with self._lock:
            self._received += 1
            if self._items.maxlen is not None and len(self._items) == self._items.maxlen:
                self._dropped += 1
            self._items.append(item)
        listener = self.listener
        if listener is not None:
            listener()

    def reject(self) -> None:
        with self._lock:
            self._rejected += 1

    def take(self):
        with self._lock:
            return self._items.popleft() if self._items else None

    def stats(self) -> QueueStats:
        with self._lock:
            return QueueStats(self._received, self._dropped, self._rejected, len(self._items))


class ZenohSubscription(_Entity):
    """Samples on a topic, queued at the QoS depth; samples without the attachment are dropped."""

    def __init__(self, node: ZenohNode, topic: str, ros_type: str, type_hash: str, qos: QoSProfile,
                 listener: Listener | None, remote_only: bool = False) -> None:
        super().__init__(node, EntityKind.SUBSCRIPTION, topic, ros_type, type_hash, qos)
        self._queue = _Queue(_queue_len(qos), listener)
        origin = _locality(remote_only)
        if qos.durability == Durability.TRANSIENT_LOCAL:
            # Asks each transient-local publisher, also those that appear later, for what it kept.
            self._sub = zenoh_ext.declare_advanced_subscriber(
                self.session._z, self.key_expr, self._on_sample, allowed_origin=origin,
                history=zenoh_ext.HistoryConfig(detect_late_publishers=True, max_samples=_queue_len(qos) or 1))
        else:
            self._sub = self.session._z.declare_subscriber(self.key_expr, self._on_sample, allowed_origin=origin)
        self._announce()

    def _on_sample(self, sample: zenoh.Sample) -> None:
        attachment = _attachment_of(sample)
        if attachment is None:
            self._queue.reject()
            return
        self._queue.push(ReceivedMessage(sample.payload.to_bytes(), attachment, str(sample.key_expr),
                                         self.session.now_ns()))

    def set_listener(self, listener: Listener | None) -> None:
        self._queue.listener = listener

    def take(self) -> ReceivedMessage | None:
        return self._queue.take()

    def stats(self) -> QueueStats:
        return self._queue.stats()

    def _undeclare(self) -> None:
        self._sub.undeclare()


@dataclass
class ServiceRequest:
    """A request waiting for its response; ``respond`` may be called later from any thread, once."""

    payload: bytes
    attachment: Attachment
    _query: zenoh.Query = field(repr=False)
    _server: ZenohService = field(repr=False)
    _done: bool = False

    def respond(self, payload: bytes) -> Attachment:
        """Reply with the request's sequence number and client GID, stamped with the server's clock."""
        if self._done:
            raise ServiceError(f"request {self.attachment.sequence_number} to {self._server.name} already answered")
        self._done = True
        attachment = self.attachment.reply_to(self._server.session.now_ns())
        try:
            self._query.reply(self._server.key_expr, payload, encoding=CDR, attachment=attachment.encode())
        finally:
            self._query.drop()  # the query is finished: the client stops waiting for more replies from us
        return attachment

    def fail(self, reason: str) -> None:
        """Answer with an error reply (the service raised); the client's call fails with ``reason``."""
        if self._done:
            return
        self._done = True
        try:
            self._query.reply_err(reason)
        finally:
            self._query.drop()


class ZenohService(_Entity):
    """A service server: a complete queryable on the service key; requests are queued until taken."""

    def __init__(self, node: ZenohNode, name: str, ros_type: str, type_hash: str, listener: Listener | None,
                 remote_only: bool = False) -> None:
        super().__init__(node, EntityKind.SERVICE, name, ros_type, type_hash, SERVICE_QOS)
        self._queue = _Queue(None, listener)
        self._queryable = self.session._z.declare_queryable(self.key_expr, self._on_query, complete=True,
                                                            allowed_origin=_locality(remote_only))
        self._announce()

    def _on_query(self, query: zenoh.Query) -> None:
        attachment = _attachment_of(query)
        if attachment is None:
            self._queue.reject()
            query.reply_err("rmw_zenoh request without a valid attachment")
            query.drop()
            return
        payload = query.payload.to_bytes() if query.payload is not None else b""
        self._queue.push(ServiceRequest(payload, attachment, query, self))

    def set_listener(self, listener: Listener | None) -> None:
        self._queue.listener = listener

    def take_request(self) -> ServiceRequest | None:
        return self._queue.take()

    def stats(self) -> QueueStats:
        return self._queue.stats()

    def _undeclare(self) -> None:
        self._queryable.undeclare()


@dataclass(frozen=True)
class ServiceResponse:
    payload: bytes
    attachment: Attachment


class ZenohClient(_Entity):
    """A service client: queries target every complete queryable, no consolidation; numbers from 1."""

    def __init__(self, node: ZenohNode, name: str, ros_type: str, type_hash: str, timeout: float,
                 remote_only: bool = False) -> None:
        super().__init__(node, EntityKind.CLIENT, name, ros_type, type_hash, SERVICE_QOS)
        self.timeout = timeout
        # A querier is what ``session.get`` does each time, declared once: it also knows whether a server
        # matches (rmw's service_server_is_available).
        self._querier = self.session._z.declare_querier(
            self.key_expr, target=zenoh.QueryTarget.ALL_COMPLETE, consolidation=zenoh.ConsolidationMode.NONE,
            timeout=timeout, allowed_destination=_locality(remote_only))
        self._seq = 1
        self._lock = threading.Lock()
        self._announce()
        self.ignored_replies = 0  # replies whose attachment is not our request's

    def service_is_ready(self) -> bool:
        """Whether a server matches now."""
        return self._querier.matching_status.matching

    def call_async(self, payload: bytes) -> Future[ServiceResponse]:
        """Send a request; the future gets the first matching reply or a :class:`ServiceError`.

        It always settles: the query stays open at most the client's ``timeout`` (seconds).
        """
        with self._lock:
            request = Attachment(self._seq, self.session.now_ns(), self.gid)
            self._seq += 1
        future: Future[ServiceResponse] = Future()
        settle = threading.Lock()

        def on_reply(reply: zenoh.Reply) -> None:
            sample = reply.ok
            with settle:
                if future.done():
                    return
                if sample is None:
                    future.set_exception(ServiceError(f"{self.name}: error reply: {reply.err.payload.to_string()}"))
                    return
                attachment = _attachment_of(sample)
                if attachment is None or (attachment.sequence_number, attachment.gid) != (
                        request.sequence_number, request.gid):
                    self.ignored_replies += 1
                    return
                future.set_result(ServiceResponse(sample.payload.to_bytes(), attachment))

        def on_finished() -> None:
            with settle:
                if not future.done():
                    future.set_exception(ServiceError(f"{self.name}: no reply within {self.timeout:g} s"))

        self._querier.get(zenoh.handlers.Callback(on_reply, on_finished), payload=payload, encoding=CDR,
                          attachment=request.encode())
        return future

    def call(self, payload: bytes) -> ServiceResponse:
        """Blocking call, for command-line tools; never from a callback."""
        return self.call_async(payload).result()

    def _undeclare(self) -> None:
        self._querier.undeclare()


class ZenohNode:
    """A ROS 2 node: an NN token and the entities created through it."""

    def __init__(self, session: ZenohSession, name: str, namespace: str, enclave: str) -> None:
        self.session = session
        self.info = NodeInfo(session.domain_id, session.zid, session._ids.next(), name, namespace, enclave)
        self._token = session._z.liveliness().declare_token(self.info.token_key())
        self._entities: list[_Entity] = []
        self._closed = False

    # ``remote_only``: the entity leaves this session's own traffic alone (the graph's Zenoh transport
    # delivers between its own endpoints in process, so Zenoh must not hand them a second copy).

    def create_publisher(self, topic: str, ros_type: str, type_hash: str,
                         qos: QoSProfile = RELIABLE_QOS, remote_only: bool = False) -> ZenohPublisher:
        return ZenohPublisher(self, topic, ros_type, type_hash, qos, remote_only)

    def create_subscription(self, topic: str, ros_type: str, type_hash: str, qos: QoSProfile = RELIABLE_QOS,
                            listener: Listener | None = None, remote_only: bool = False) -> ZenohSubscription:
        return ZenohSubscription(self, topic, ros_type, type_hash, qos, listener, remote_only)

    def create_service(self, name: str, ros_type: str, type_hash: str,
                       listener: Listener | None = None, remote_only: bool = False) -> ZenohService:
        return ZenohService(self, name, ros_type, type_hash, listener, remote_only)

    def create_client(self, name: str, ros_type: str, type_hash: str,
                      timeout: float = DEFAULT_SERVICE_TIMEOUT_S, remote_only: bool = False) -> ZenohClient:
        return ZenohClient(self, name, ros_type, type_hash, timeout, remote_only)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for entity in reversed(self._entities):
            entity.close()
        self._token.undeclare()


class GraphWatcher:
    """The graph kept current by a liveliness subscriber; ``on_change(info, alive)`` runs on a Zenoh thread."""

    def __init__(self, session: ZenohSession,
                 on_change: Callable[[NodeInfo | EndpointInfo, bool], None] | None = None) -> None:
        self._view = GraphView()
        self._lock = threading.Lock()
        self._on_change = on_change
        self._closed = False
        self._sub = session._z.liveliness().declare_subscriber(
            liveliness_selector(session.domain_id), self._on_sample, history=True)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        alive = sample.kind == zenoh.SampleKind.PUT
        with self._lock:
            info = self._view.apply(str(sample.key_expr), alive)
        if info is not None and self._on_change is not None:
            self._on_change(info, alive)

    def snapshot(self) -> GraphView:
        with self._lock:
            return GraphView(dict(self._view.nodes), dict(self._view.endpoints), self._view.ignored)

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._sub.undeclare()


class ZenohSession:
    """One Zenoh session per process (rmw_zenoh's context): opens on construction, ``close`` ends it."""

    def __init__(self, settings: SessionSettings | None = None, *, domain_id: int | None = None,
                 distro: str = names.DEFAULT_DISTRO, now_ns: Callable[[], int] = time.time_ns) -> None:
        settings = settings or SessionSettings()
        self.settings = settings
        self.domain_id = names.check_domain_id(names.domain_id_from_env() if domain_id is None else domain_id)
        self.distro = names.check_distro(distro)
        self.now_ns = now_ns
        self._ids = EntityIds()
        self._nodes: list[ZenohNode] = []
        self._watchers: list[GraphWatcher] = []
        self._z = open_zenoh(settings)
        self.zid = str(self._z.zid())
        self._shared_memory = _SharedMemory()

    def create_node(self, name: str, namespace: str = "/", enclave: str = "") -> ZenohNode:
        node = ZenohNode(self, name, namespace, enclave)
        self._nodes.append(node)
        return node

    def graph(self, timeout: float = 2.0, attempts: int = 2) -> GraphView:
        """Every token in the domain now, from liveliness gets (each waits for its answers, at most ``timeout``).

        eclipse-zenoh 1.10 answers about one liveliness get in a hundred with fewer tokens than exist (often
        none), so this takes the union of ``attempts`` gets. A long-lived reader wants :meth:`watch_graph`.
        """
        keys: set[str] = set()
        for _ in range(attempts):
            replies = self._z.liveliness().get(liveliness_selector(self.domain_id), timeout=timeout)
            keys.update(str(r.ok.key_expr) for r in replies if r.ok is not None)
        return GraphView.from_keys(sorted(keys))

    def watch_graph(self, on_change: Callable[[NodeInfo | EndpointInfo, bool], None] | None = None) -> GraphWatcher:
        watcher = GraphWatcher(self, on_change)
        self._watchers.append(watcher)
        return watcher

    def routers(self) -> list[str]:
        return [str(z) for z in self._z.info.routers_zid()]

    def peers(self) -> list[str]:
        return [str(z) for z in self._z.info.peers_zid()]

    def links(self) -> list[tuple[str, str]]:
        """(source, destination) locators of every open link, to check where traffic goes."""
        return [(str(link.src), str(link.dst)) for link in self._z.info.links()]

    def close(self) -> None:
        if self._z.is_closed():
            return
        for watcher in self._watchers:
            watcher.close()
        for node in reversed(self._nodes):
            node.close()
        self._z.close()

    def __enter__(self) -> ZenohSession:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()


__all__ = [
    "GraphWatcher", "ReceivedMessage", "ServiceError", "ServiceRequest", "ServiceResponse", "ZenohClient",
    "ZenohNode", "ZenohPublisher", "ZenohService", "ZenohSession", "ZenohSubscription",
]
