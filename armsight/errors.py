"""Errors a user can act on. The CLI prints them in one line and exits non-zero."""

from __future__ import annotations

import time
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
