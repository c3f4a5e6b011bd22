"""The executor: the clock, timers, tasks, and the work the transport and other threads hand in.

Everything runs in the thread that calls :meth:`Executor.spin_once` or :meth:`Executor.run`. One spin
runs, in this order: callables posted since the last spin (late-joiner deliveries, calls from other
threads), the transport's arrived work (service requests and their responses), every timer due, every task
ready. :meth:`run` advances the clock from one due time to the next (under the simulator advancing the
clock steps the physics); pending work is due at once, so a service call costs a spin, not simulated time,
and a run stays a pure function of its inputs.
"""

from __future__ import annotations

import concurrent.futures
import heapq
import itertools
import math
import threading
from collections import deque
from collections.abc import Callable, Generator
from typing import Any, Protocol

from armsight.graph.futures import Future, GraphError

# A due time within this of the clock counts as reached (clocks that step in fixed increments land near it).
TIME_EPS = 1e-9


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


class WorkSource(Protocol):
    """What the executor polls at each spin (the transport)."""

    def has_work(self) -> bool: ...

    def deliver(self) -> int: ...


class Timer:
    def __init__(self, executor: Executor, period: float, callback: Callable[[], None], node: Any = None) -> None:
        if period <= 0:
            raise GraphError(f"timer period must be positive (got {period})")
        self._executor = executor
        self.timer_period_ns = int(round(period * 1e9))
        self.period = float(period)
        self.callback = callback
        self.node = node
        self.cancelled = False
        self._due = executor.clock.now() + self.period
        self._serial = 0
        executor._schedule(self)

    @property
    def due(self) -> float:
        return self._due

    def cancel(self) -> None:
        self.cancelled = True

    def is_canceled(self) -> bool:
        return self.cancelled

    def reset(self) -> None:
        self.cancelled = False
        self._due = self._executor.clock.now() + self.period
        self._executor._schedule(self)

    def _fire(self) -> None:
        self._due += self.period
        now = self._executor.clock.now()
        if self._due <= now - TIME_EPS:
            # Behind by whole periods (a wall clock and a slow callback): skip them, as rcl's timers do,
            # rather than fire back to back. Under a simulated clock the run steps to every due time and
            # this never happens.
            self._due += self.period * math.ceil((now - self._due) / self.period)
        self._executor._schedule(self)
        self.callback()


# What a task may yield: seconds to wait, a condition to wait for, a Future to await, or None (next spin).
TaskStep = float | int | Callable[[], bool] | Future | None


class Task:
    """A generator run by the executor: ``yield 0.5`` waits half a second of graph time, ``yield pred``
    waits until ``pred()`` is true (checked at every spin), ``yield future`` waits for a service's answer
    and evaluates to its result (``resp = yield client.call_async(req)``; what the service raised is raised
    at the yield), ``yield None`` waits for the next spin. The sequences of the apps (pick, carry, place)
    are written this way: a state machine you can read."""

    def __init__(self, executor: Executor, gen: Generator[TaskStep, Any, Any], name: str) -> None:
        self._executor = executor
        self._gen = gen
        self.name = name
        self.done = False
        self.cancelled = False
        self.result: Any = None
        self.error: BaseException | None = None
        self._wake: float | None = None
        self._until: Callable[[], bool] | None = None
        self._awaiting: Future | None = None

    def cancel(self) -> None:
        if not self.done:
            self.cancelled = True
            self.done = True
            self._gen.close()

    def _ready(self, now: float) -> bool:
        if self.done:
            return False
        if self._awaiting is not None:
            return self._awaiting.done()
        if self._wake is not None:
            return now + TIME_EPS >= self._wake
        if self._until is not None:
            return bool(self._until())
        return True

    def _step(self) -> None:
        awaited, self._awaiting = self._awaiting, None
        self._wake = None
        self._until = None
        try:
            if awaited is not None and awaited.exception() is not None:
                step = self._gen.throw(awaited.exception())  # type: ignore[arg-type]
            else:
                step = self._gen.send(awaited.result() if awaited is not None else None)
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
        if isinstance(step, Future):
            self._awaiting = step
        elif callable(step):
            self._until = step
        else:
            self._wake = self._executor.clock.now() + max(0.0, float(step))


class Executor:
    """Timers, tasks and posted work on one clock. ``work`` is polled at every spin (the transport)."""

    def __init__(self, clock: ClockLike | None = None) -> None:
        self.clock: ClockLike = clock if clock is not None else ManualClock()
        self.work: WorkSource | None = None
        self._timer_heap: list[tuple[float, int, Timer]] = []
        self._order = itertools.count()
        self._tasks: list[Task] = []
        self._posted: deque[Callable[[], None]] = deque()  # from this thread: no lock needed
        self._lock = threading.Lock()
        self._threadsafe: deque[tuple[Callable[[], Any], concurrent.futures.Future]] = deque()
        self._closed = False
        self._spinning = False
        self._ok = True
        self.shutdown_reason = ""

    # ------------------------------------------------------------------ timers, tasks, posted work

    def create_timer(self, period: float, callback: Callable[[], None], node: Any = None) -> Timer:
        return Timer(self, period, callback, node)

    def create_task(self, gen: Generator[TaskStep, Any, Any], name: str = "task") -> Task:
        task = Task(self, gen, name)
        self._tasks.append(task)
        return task

    def post(self, fn: Callable[[], None]) -> None:
        """Run ``fn`` at the next spin (from the executor's own thread)."""
        self._posted.append(fn)

    def call_soon_threadsafe(self, fn: Callable[[], Any]) -> concurrent.futures.Future:
        """From any thread: run ``fn`` in the executor's thread at its next spin; the returned future gets
        what it returns (or raises). Refused once the executor is closed."""
        fut: concurrent.futures.Future = concurrent.futures.Future()
        with self._lock:
            if self._closed:
                raise GraphError("the graph is closed")
            self._threadsafe.append((fn, fut))
        return fut

    def close(self) -> None:
        """No more spins: calls still waiting from other threads fail with GraphError; timers, tasks and
        posted work are dropped (with them the callbacks that hold their nodes)."""
        with self._lock:
            self._closed = True
            pending, self._threadsafe = list(self._threadsafe), deque()
        for _, fut in pending:
            if fut.set_running_or_notify_cancel():
                fut.set_exception(GraphError("the graph closed before the call ran"))
        for task in self._tasks:
            task.cancel()
        self._tasks.clear()
        for _, _, timer in self._timer_heap:
            timer.cancel()
        self._timer_heap.clear()
        self._posted.clear()

    def in_callback(self) -> bool:
        """True inside a spin: a timer, a task step, a subscription or a service callback is running."""
        return self._spinning

    def _schedule(self, timer: Timer) -> None:
        timer._serial = next(self._order)
        heapq.heappush(self._timer_heap, (timer._due, timer._serial, timer))

    def _live_timers(self) -> None:
        # Drop heap entries of cancelled timers and of timers rescheduled since (stale serials).
        heap = self._timer_heap
        while heap and (heap[0][2].cancelled or heap[0][1] != heap[0][2]._serial):
            heapq.heappop(heap)

    def has_pending_work(self) -> bool:
        return bool(self._posted or self._threadsafe or (self.work is not None and self.work.has_work()))

    def next_due(self) -> float | None:
        """The earliest time something is due (a timer or a sleeping task); now if a task is runnable or
        work is waiting."""
        self._live_timers()
        due = self._timer_heap[0][0] if self._timer_heap else None
        now = self.clock.now()
        if self.has_pending_work():
            return now if due is None else min(due, now)
        for task in self._tasks:
            if task.done:
                continue
            if task._awaiting is not None:
                if not task._awaiting.done():
                    continue  # its answer comes with the work above
                t = now
            elif task._wake is not None:
                t = task._wake
            else:
                # Waiting on a condition or for the next spin: conditions change only when something
                # else runs, so they are checked at the next due time; a bare ``yield None`` is due now.
                if task._until is not None:
                    continue
                t = now
            due = t if due is None else min(due, t)
        return due

    def _run_pending(self) -> int:
        ran = 0
        while self._posted and self._ok:
            self._posted.popleft()()
            ran += 1
        while self._ok:
            with self._lock:
                if not self._threadsafe:
                    break
                fn, fut = self._threadsafe.popleft()
            if not fut.set_running_or_notify_cancel():
                continue
            try:
                fut.set_result(fn())
            except BaseException as exc:  # handed to the caller's thread, not raised here
                fut.set_exception(exc)
            ran += 1
        if self._ok and self.work is not None and self.work.has_work():
            ran += self.work.deliver()
        return ran

    def deliver_until(self, future: Future) -> None:
        """Hand over arrived work (never timers or tasks) until ``future`` is done: what a blocking call
        outside every callback waits with."""
        if self._spinning:
            raise GraphError("a blocking call inside a callback would stall the graph; use call_async and "
                             "yield the future from a task (or add a done callback)")
        self._spinning = True
        try:
            while not future.done() and self.has_pending_work():
                self._run_pending()
        finally:
            self._spinning = False
        if not future.done():
            raise GraphError("no answer: nothing left to deliver")

    def spin_once(self, now: float | None = None) -> int:
        """Run posted work, then fire every timer and step every task that is due now (or at ``now``);
        returns how many ran."""
        if self._spinning:
            raise GraphError("spin_once inside a callback")
        self._spinning = True
        try:
            ran = self._run_pending()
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
        finally:
            self._spinning = False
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
                # A clock that follows another process's (/clock) returns early when work arrives: that
                # work is handled now, and nothing due at the target runs before its time.
                if self.clock.now() < target - TIME_EPS and self.clock.now() <= now and not self.has_pending_work():
                    if getattr(self.clock, "wakes_for_work", False):
                        # Woken for work an earlier spin has handled already (it arrived while that spin
                        # ran): nothing is due yet, so wait again.
                        continue
                    # A clock that moves in fixed steps refused a sliver shorter than its step: what
                    # was due in that sliver runs now rather than never.
                    self.spin_once(now=target)
                    continue
            self.spin_once()

    # ------------------------------------------------------------------ lifecycle

    def ok(self) -> bool:
        return self._ok

    def shutdown(self, reason: str = "") -> None:
        if self._ok:
            self._ok = False
            self.shutdown_reason = reason
