"""How a run ends, and what it leaves however it ends: the arm stopped, the files complete.

A run ends because the app was done (``ended`` is then its own reason, e.g. "done"), because its duration
ran out ("duration"), because of Ctrl-C ("interrupted"), SIGTERM ("terminated") or an error
("error: ..."). Whichever it was, bringup stops the arm, closes the video and writes ``summary.json``;
:func:`ended_by` names the reason for an exception, :class:`MoveWatch` remembers the last move so that a
move cut short by the end of the run is said so, and files are written atomically (a temporary name in the
same folder, then :func:`os.replace`): a reader never sees half a file.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from armsight.errors import Terminated

# ``armsight run``'s exit status when the duration ran out while the app was still at work (the arm is
# stopped where it was); 0 done, 2 bad input or a device error, 130 Ctrl-C, 143 SIGTERM.
EXIT_OUT_OF_TIME = 3


def ended_by(exc: BaseException) -> str:
    """``ended`` in summary.json for a run that ended with ``exc``."""
    if isinstance(exc, Terminated):
        return "terminated"
    if isinstance(exc, KeyboardInterrupt):
        return "interrupted"
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return f"error: {text}"


@dataclass
class LastMove:
    sent_at: float  # the run's clock
    duration_s: float
    targets: tuple[tuple[int, int], ...]

    def remaining(self, now: float) -> float:
        return max(0.0, self.sent_at + self.duration_s - now)


class MoveWatch:
    """A servo bus that remembers its last move (on the run's clock) and passes everything else through."""

    def __init__(self, bus: Any, clock: Any) -> None:
        self._bus = bus
        self._clock = clock
        self.last: LastMove | None = None

    def move(self, duration_s: float, targets: Sequence[tuple[int, int]]) -> None:
        self._bus.move(duration_s, targets)
        self.last = LastMove(self._clock.now(), float(duration_s), tuple((int(i), int(p)) for i, p in targets))

    def read_positions(self, servo_ids: Sequence[int]) -> dict[int, int]:
        return self._bus.read_positions(servo_ids)

    def stop(self) -> None:
        self._bus.stop()

    def in_flight(self, now: float) -> LastMove | None:
        """The last move, when its ramp had not ended by ``now``."""
        if self.last is not None and self.last.remaining(now) > 1e-6:
            return self.last
        return None

    def __getattr__(self, name: str) -> Any:
        return getattr(self._bus, name)


def write_atomic(path: Path, data: bytes | str) -> Path:
    """Write ``path`` through a temporary file in its folder and a rename: all of it or nothing."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def write_json_atomic(path: Path, obj: Any) -> Path:
    return write_atomic(path, json.dumps(obj, indent=2, default=str) + "\n")


def unique_run_dir(root: Path = Path("runs"), now: datetime | None = None) -> Path:
    """``runs/<UTC time>/``, created here and now; a second run in the same second gets ``<time>-2``, then
    ``-3``...: ``mkdir`` without ``exist_ok`` is the arbiter, so two runs never share a folder."""
    stamp = (now or datetime.now(UTC)).strftime("%Y-%m-%dT%H-%M-%SZ")
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    n = 1
    while True:
        path = root / (stamp if n == 1 else f"{stamp}-{n}")
        try:
            path.mkdir()
            return path
        except FileExistsError:
            n += 1


def plain_options(options: dict[str, Any]) -> dict[str, Any]:
    """The command's options as JSON values (paths as text), internals left out."""
    out: dict[str, Any] = {}
    for key, value in sorted(options.items()):
        if key.startswith("_") or key in ("group", "command", "rest"):
            continue
        if isinstance(value, Path):
            value = str(value)
        elif not isinstance(value, str | int | float | bool | type(None) | list | tuple | dict):
            value = str(value)
        out[key] = value
    return out


# Config files an app may read: (option, file name in --config-dir).
CONFIG_FILES = (("lab_config", "lab_config.yaml"), ("camera_info", None), ("transform", "transform.yaml"),
                ("calibration", "calibration.yaml"))


def config_files_used(options: dict[str, Any]) -> list[str]:
    """The config files a run could read: those its flags name, and those present in ``--config-dir``."""
    found: list[str] = []
    folder = options.get("config_dir")
    for key, name in CONFIG_FILES:
        given = options.get(key)
        if isinstance(given, str | Path) and given and Path(given).is_file():
            found.append(str(given))
        elif folder is not None and name is not None and (Path(folder) / name).is_file():
            found.append(str(Path(folder) / name))
    return found
