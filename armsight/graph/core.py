"""A thin in-process node graph in rclpy's vocabulary: nodes, topics, services, timers and one clock.

Everything runs in the caller's thread. ``publish`` hands a message to every subscription of its topic in
subscription order; a message published from inside a callback is queued and delivered once the current
delivery is over, so every subscriber sees messages in publish order and callbacks never nest. Services are
plain synchronous calls. Timers and tasks fire when :meth:`Graph.spin_once` finds them due on the graph's
clock; :meth:`Graph.run` advances the clock from one due time to the next (under the simulator advancing the
clock steps the physics), which makes a run a pure function of its inputs.

Names resolve as in ROS 2: ``/abs/name`` stays, ``name`` becomes ``/name``, ``~/name`` becomes
``/<node name>/name``.
"""

from __future__ import annotations

import heapq
import itertools
from collections import deque
from collections.abc import Callable, Generator
from dataclasses import dataclass
from typing import Any, Protocol

from armsight.errors import ArmsightError

# A due time within this of the clock counts as reached (clocks that step in fixed increments land near it).
TIME_EPS = 1e-9


class GraphError(ArmsightError):
    """Misuse of the graph: a service that does not exist, a topic used with two message types."""


class ClockLike(Protocol):
    def now(self) -> float: ...


class ManualClock:
    """A clock that moves only when told to: for tests, file cameras and anything without physics."""

    def __init__(self, start: float = 0.0) -> None:
        self._t = float(start)

    def now(self) -> float:
        return self._t

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            self._t += float(seconds)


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


class Publisher:
    def __init__(self, graph: Graph, topic: str, msg_type: type) -> None:
        self._graph = graph
        self.topic_name = topic
        self.msg_type = msg_type

    def publish(self, msg: Any) -> None:
        if not isinstance(msg, self.msg_type):
            raise GraphError(f"{self.topic_name}: expected {self.msg_type.__name__}, got {type(msg).__name__}")
        self._graph._publish(self.topic_name, msg)

    def get_subscription_count(self) -> int:
        return self._graph.count_subscribers(self.topic_name)


class Subscription:
    def __init__(self, topic: str, msg_type: type, callback: Callable[[Any], None], node: Node) -> None:
        self.topic_name = topic
        self.msg_type = msg_type
        self.callback = callback
        self.node = node


class Service:
    def __init__(self, name: str, srv_type: type, callback: Callable[[Any, Any], Any], node: Node) -> None:
        self.srv_name = name
        self.srv_type = srv_type
        self.callback = callback
        self.node = node


class Future:
    """The result of ``call_async``; under this graph it is always done when returned."""

    def __init__(self, result: Any) -> None:
        self._result = result

    def done(self) -> bool:
        return True

    def result(self) -> Any:
        return self._result


class Client:
    def __init__(self, graph: Graph, name: str, srv_type: type) -> None:
        self._graph = graph
        self.srv_name = name
        self.srv_type = srv_type

    def service_is_ready(self) -> bool:
        return self.srv_name in self._graph._services

    def wait_for_service(self, timeout_sec: float | None = None) -> bool:
        # No discovery: a service exists or it does not.
        return self.service_is_ready()

    def call(self, request: Any) -> Any:
        return self._graph.call_service(self.srv_name, request)

    def call_async(self, request: Any) -> Future:
        return Future(self.call(request))


class Timer:
    def __init__(self, graph: Graph, period: float, callback: Callable[[], None], node: Node | None) -> None:
        if period <= 0:
            raise GraphError(f"timer period must be positive (got {period})")
        self._graph = graph
        self.timer_period_ns = int(round(period * 1e9))
        self.period = float(period)
        self.callback = callback
        self.node = node
        self.cancelled = False
        self._due = graph.clock.now() + self.period
        self._serial = 0
        graph._schedule(self)

    @property
    def due(self) -> float:
        return self._due

    def cancel(self) -> None:
        self.cancelled = True

    def is_canceled(self) -> bool:
        return self.cancelled

    def reset(self) -> None:
        self.cancelled = False
        self._due = self._graph.clock.now() + self.period
        self._graph._schedule(self)

    def _fire(self) -> None:
        self._due += self.period
        self._graph._schedule(self)
        self.callback()


# What a task may yield: seconds to wait, a condition to wait for, or None to wait for the next spin.
TaskStep = float | int | Callable[[], bool] | None


class Task:
    """A generator run by the graph: ``yield 0.5`` waits half a second of graph time, ``yield pred`` waits
    until ``pred()`` is true (checked at every spin), ``yield None`` waits for the next spin. The
    sequences of the apps (pick, carry, place) are written this way: a state machine you can read."""

    def __init__(self, graph: Graph, gen: Generator[TaskStep, None, Any], name: str) -> None:
        self._graph = graph
        self._gen = gen
        self.name = name
        self.done = False
        self.cancelled = False
        self.result: Any = None
        self.error: BaseException | None = None
        self._wake: float | None = None
        self._until: Callable[[], bool] | None = None

    def cancel(self) -> None:
        if not self.done:
            self.cancelled = True
            self.done = True
            self._gen.close()

    def _ready(self, now: float) -> bool:
        if self.done:
            return False
        if self._wake is not None:
            return now + TIME_EPS >= self._wake
        if self._until is not None:
            return bool(self._until())
        return True

    def _step(self) -> None:
        self._wake = None
        self._until = None
        try:
            step = next(self._gen)
        except StopIteration as stop:
            self.done = True
            self.result = stop.value
            return
        except Exception as exc:
            self.done = True
            self.error = exc
            raise
        if step is None:
            return
        if callable(step):
            self._until = step
        else:
            self._wake = self._graph.clock.now() + max(0.0, float(step))


class Node:
    """rclpy.node.Node's vocabulary over a :class:`Graph`."""

    def __init__(self, graph: Graph, node_name: str, namespace: str = "") -> None:
        self.graph = graph
        self._name = node_name
        self._namespace = namespace
        self._subscriptions: list[Subscription] = []
        self._services: list[Service] = []
        self._timers: list[Timer] = []
        self._tasks: list[Task] = []
        self._logger = Logger(graph, node_name)
        graph._add_node(self)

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

    def create_publisher(self, msg_type: type, topic: str, qos_profile: int = 1) -> Publisher:
        name = self.resolve(topic)
        self.graph._declare_topic(name, msg_type)
        return Publisher(self.graph, name, msg_type)

    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None],
                            qos_profile: int = 1) -> Subscription:
        name = self.resolve(topic)
        self.graph._declare_topic(name, msg_type)
        sub = Subscription(name, msg_type, callback, self)
        self.graph._subscribe(sub)
        self._subscriptions.append(sub)
        return sub

    def destroy_subscription(self, sub: Subscription) -> None:
        self.graph._unsubscribe(sub)
        if sub in self._subscriptions:
            self._subscriptions.remove(sub)

    def create_service(self, srv_type: type, srv_name: str, callback: Callable[[Any, Any], Any]) -> Service:
        name = self.resolve(srv_name)
        srv = Service(name, srv_type, callback, self)
        self.graph._add_service(srv)
        self._services.append(srv)
        return srv

    def destroy_service(self, srv: Service) -> None:
        self.graph._services.pop(srv.srv_name, None)
        if srv in self._services:
            self._services.remove(srv)

    def create_client(self, srv_type: type, srv_name: str) -> Client:
        return Client(self.graph, self.resolve(srv_name), srv_type)

    def create_timer(self, timer_period_sec: float, callback: Callable[[], None]) -> Timer:
        timer = Timer(self.graph, timer_period_sec, callback, self)
        self._timers.append(timer)
        return timer

    def destroy_timer(self, timer: Timer) -> None:
        timer.cancel()
        if timer in self._timers:
            self._timers.remove(timer)

    def create_task(self, gen: Generator[TaskStep, None, Any], name: str = "task") -> Task:
        task = self.graph._add_task(gen, f"{self._name}.{name}")
        self._tasks.append(task)
        return task

    def destroy_node(self) -> None:
        for sub in list(self._subscriptions):
            self.destroy_subscription(sub)
        for srv in list(self._services):
            self.destroy_service(srv)
        for timer in list(self._timers):
            self.destroy_timer(timer)
        for task in self._tasks:
            task.cancel()
        self._tasks.clear()
        self.graph._nodes.pop(self._name, None)


class Graph:
    """The topics, services, timers, tasks and clock that nodes share. One per run."""

    def __init__(self, clock: ClockLike | None = None,
                 log_sink: Callable[[LogRecord], None] | None = None) -> None:
        self.clock: ClockLike = clock if clock is not None else ManualClock()
        self.log_sink = log_sink
        self.log: list[LogRecord] = []
        self._nodes: dict[str, Node] = {}
        self._topic_types: dict[str, type] = {}
        self._subs: dict[str, list[Subscription]] = {}
        self._services: dict[str, Service] = {}
        self._timer_heap: list[tuple[float, int, Timer]] = []
        self._order = itertools.count()
        self._tasks: list[Task] = []
        self._queue: deque[tuple[str, Any]] = deque()
        self._delivering = False
        self._ok = True
        self.shutdown_reason = ""

    # ------------------------------------------------------------------ nodes, topics, services

    def create_node(self, node_name: str, namespace: str = "") -> Node:
        return Node(self, node_name, namespace)

    def _add_node(self, node: Node) -> None:
        if node.get_name() in self._nodes:
            raise GraphError(f"a node named {node.get_name()!r} already exists")
        self._nodes[node.get_name()] = node

    def node_names(self) -> list[str]:
        return list(self._nodes)

    def _declare_topic(self, name: str, msg_type: type) -> None:
        known = self._topic_types.setdefault(name, msg_type)
        if known is not msg_type:
            raise GraphError(f"topic {name} carries {known.__name__}, not {msg_type.__name__}")

    def topic_names_and_types(self) -> list[tuple[str, str]]:
        return sorted((n, t.__name__) for n, t in self._topic_types.items())

    def count_subscribers(self, topic: str) -> int:
        return len(self._subs.get(resolve_name(topic), ()))

    def _subscribe(self, sub: Subscription) -> None:
        self._subs.setdefault(sub.topic_name, []).append(sub)

    def _unsubscribe(self, sub: Subscription) -> None:
        subs = self._subs.get(sub.topic_name, [])
        if sub in subs:
            subs.remove(sub)

    def _publish(self, topic: str, msg: Any) -> None:
        self._queue.append((topic, msg))
        if self._delivering:
            return
        self._delivering = True
        try:
            while self._queue:
                name, m = self._queue.popleft()
                # A copy: a callback may subscribe or unsubscribe while we deliver.
                for sub in list(self._subs.get(name, ())):
                    sub.callback(m)
        finally:
            self._delivering = False
            self._queue.clear()

    def _add_service(self, srv: Service) -> None:
        if srv.srv_name in self._services:
            raise GraphError(f"service {srv.srv_name} already exists")
        self._services[srv.srv_name] = srv

    def service_names(self) -> list[str]:
        return sorted(self._services)

    def call_service(self, name: str, request: Any) -> Any:
        srv = self._services.get(resolve_name(name))
        if srv is None:
            raise GraphError(f"no service {name}")
        response = srv.srv_type.Response()
        result = srv.callback(request, response)
        return response if result is None else result

    # ------------------------------------------------------------------ time

    def _schedule(self, timer: Timer) -> None:
        timer._serial = next(self._order)
        heapq.heappush(self._timer_heap, (timer._due, timer._serial, timer))

    def _add_task(self, gen: Generator[TaskStep, None, Any], name: str) -> Task:
        task = Task(self, gen, name)
        self._tasks.append(task)
        return task

    def _live_timers(self) -> None:
        # Drop heap entries of cancelled timers and of timers rescheduled since (stale serials).
        heap = self._timer_heap
        while heap and (heap[0][2].cancelled or heap[0][1] != heap[0][2]._serial):
            heapq.heappop(heap)

    def next_due(self) -> float | None:
        """The earliest time something is due (a timer or a sleeping task); now if a task is runnable."""
        self._live_timers()
        due = self._timer_heap[0][0] if self._timer_heap else None
        now = self.clock.now()
        for task in self._tasks:
            if task.done:
                continue
            if task._wake is not None:
                t = task._wake
            else:
                # Waiting on a condition or for the next spin: conditions change only when something
                # else runs, so they are checked at the next due time; a bare ``yield None`` is due now.
                if task._until is not None:
                    continue
                t = now
            due = t if due is None else min(due, t)
        return due

    def spin_once(self, now: float | None = None) -> int:
        """Fire every timer and step every task that is due now (or at ``now``); returns how many ran."""
        ran = 0
        now = self.clock.now() if now is None else max(now, self.clock.now())
        while self._ok:
            self._live_timers()
            if not self._timer_heap or self._timer_heap[0][0] > now + TIME_EPS:
                break
            _, _, timer = heapq.heappop(self._timer_heap)
            timer._fire()
            ran += 1
        for task in list(self._tasks):
            if not self._ok:
                break
            if task._ready(now):
                task._step()
                ran += 1
        self._tasks = [t for t in self._tasks if not t.done]
        return ran

    def run(self, until: float, advance: Callable[[float], None] | None = None,
            should_stop: Callable[[], bool] | None = None) -> None:
        """Advance the clock from due time to due time up to ``until`` (or shutdown), spinning at each.

        ``advance(seconds)`` moves the clock (the simulator's sleep steps physics); the default is the
        clock's own ``sleep``.
        """
        step = advance if advance is not None else self.clock.sleep  # type: ignore[attr-defined]
        while self._ok and not (should_stop and should_stop()):
            now = self.clock.now()
            if now >= until - TIME_EPS:
                break
            due = self.next_due()
            target = until if due is None else min(max(due, now), until)
            if target > now + TIME_EPS:
                step(target - now)
                if self.clock.now() < target - TIME_EPS and self.clock.now() <= now:
                    # A clock that moves in fixed steps refused a sliver shorter than its step: what
                    # was due in that sliver runs now rather than never.
                    self.spin_once(now=target)
                    continue
            self.spin_once()

    # ------------------------------------------------------------------ lifecycle and logs

    def ok(self) -> bool:
        return self._ok

    def shutdown(self, reason: str = "") -> None:
        if self._ok:
            self._ok = False
            self.shutdown_reason = reason

    def _emit_log(self, record: LogRecord) -> None:
        self.log.append(record)
        if self.log_sink is not None:
            self.log_sink(record)
