"""The graph's futures: what ``Client.call_async`` returns and a task may ``yield``.

A future is completed by the executor's thread (the transport hands a service's response over at a spin)
and its done callbacks run there, in the order they were added. Another thread that wants a result waits
on a ``concurrent.futures.Future`` instead (see ``Graph.call_service_threadsafe``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from armsight.errors import ArmsightError


class GraphError(ArmsightError):
    """Misuse of the graph: a service that does not exist, a topic used with two message types."""


class Future:
    """rclpy.task.Future's vocabulary: ``done``, ``result``, ``exception``, ``add_done_callback``."""

    __slots__ = ("_done", "_cancelled", "_result", "_exception", "_callbacks")

    def __init__(self) -> None:
        self._done = False
        self._cancelled = False
        self._result: Any = None
        self._exception: BaseException | None = None
        self._callbacks: list[Callable[[Future], None]] = []

    def done(self) -> bool:
        return self._done

    def cancelled(self) -> bool:
        return self._cancelled

    def result(self) -> Any:
        """The result; raises what the service raised, or GraphError while it is not done yet."""
        if not self._done:
            raise GraphError("the future is not done yet: yield it from a task (or add a done callback)")
        if self._cancelled:
            raise GraphError("the future was cancelled")
        if self._exception is not None:
            raise self._exception
        return self._result

    def exception(self) -> BaseException | None:
        return self._exception

    def set_result(self, result: Any) -> None:
        if self._done:
            return
        self._result = result
        self._finish()

    def set_exception(self, exc: BaseException) -> None:
        if self._done:
            return
        self._exception = exc
        self._finish()

    def cancel(self) -> bool:
        if self._done:
            return False
        self._cancelled = True
        self._finish()
        return True

    def add_done_callback(self, fn: Callable[[Future], None]) -> None:
        """``fn(future)`` once it is done (at once when it already is)."""
        if self._done:
            fn(self)
        else:
            self._callbacks.append(fn)

    def _finish(self) -> None:
        self._done = True
        callbacks, self._callbacks = self._callbacks, []
        for fn in callbacks:
            fn(self)
