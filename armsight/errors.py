"""Errors a user can act on. The CLI prints them in one line and exits non-zero."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


class ArmsightError(Exception):
    """Base of every error armsight raises on purpose (bad input, unreachable target, missing device)."""


class ConfigError(ArmsightError):
    """A configuration file or setting is wrong: names the file, the key and the offending value."""

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None,
                 value: Any = None) -> None:
        self.file = file
        self.key = key
        self.value = value
        where = ", ".join(p for p in (f"file {file}" if file else "", f"key {key}" if key else "") if p)
        text = f"{where}: {message}" if where else message
        if value is not None:
            text += f" (got {value!r})"
        super().__init__(text)


class UnreachableError(ArmsightError):
    """A motion target the arm cannot reach; nothing was moved."""


class DeviceError(ArmsightError):
    """A device (controller board, camera, renderer) is missing or did not answer."""


class Terminated(SystemExit):
    """SIGTERM (what ``kill``, systemd and ``docker stop`` send) turned into an exception, so that a run
    unwinds through every ``finally`` and ``close`` as Ctrl-C does: the servos stop, the video and
    summary.json are written. Uncaught, it exits with ``128 + signum`` (143) like the default action.
    ``at``: the wall time (:func:`time.time`) the signal was handled."""

    def __init__(self, signum: int = 15, at: float | None = None) -> None:
        self.signum = signum
        self.at = time.time() if at is None else at
        super().__init__(128 + signum)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) as the CLI raises it: a KeyboardInterrupt that knows when the signal came (``at``)."""

    def __init__(self, at: float | None = None) -> None:
        self.at = time.time() if at is None else at
        super().__init__()


class _Deferral:
    depth = 0
    pending: BaseException | None = None


@contextmanager
def signals_deferred() -> Iterator[None]:
    """A few statements that must not be split by Ctrl-C or SIGTERM (a video frame written and counted):
    the exception the CLI's handler would raise inside is raised when the block ends. The servos are not
    kept waiting: the board's own handler writes its stop frame before it gets here."""
    _Deferral.depth += 1
    try:
        yield
    finally:
        _Deferral.depth -= 1
        if _Deferral.depth == 0 and _Deferral.pending is not None:
            exc, _Deferral.pending = _Deferral.pending, None
            raise exc


def raise_now_or_deferred(exc: BaseException) -> None:
    """What a signal handler calls: raise ``exc``, or keep it for the end of a :func:`signals_deferred` block."""
    if _Deferral.depth > 0:
        if _Deferral.pending is None:
            _Deferral.pending = exc
        return
    raise exc
