"""serial-link faults against the board emulator: armsight eval faults --json

A fixed matrix: each reply fault of the board emulator (``python -m armsight.devices.emulator``) at 0 %, 10 %
and 30 % (``drop``, ``corrupt``, ``garbage``), replies 200 ms late (``delay``), a 2 s board reset after the
first move or read (``reset``) and a port that vanishes (``vanish``), against ``robot doctor``, ``robot
move`` and ``run path_planning`` (on a rendered wrist image, ``--camera file:``). Every cell is a fresh
emulator and the command as a subprocess with a timeout; the emulator's frame log tells whether the servos
were stopped. Each cell's ``result``:

- ``completed``: the command did its job (exit status 0; the run ``ended: done``);
- ``stopped``: it gave up cleanly: a non-zero status with a one-line ``armsight: error:`` (or the run's
  out-of-time warning, or the doctor's diagnosis), no traceback, and the servos stopped (a stop frame after
  the last move; with a vanished port nothing can reach the board, so that check does not apply);
- ``failed``: a hang (the timeout), a traceback, or servos left moving.

Not part of CI: the whole matrix takes a few minutes. ``--cells`` picks cells by ``command/fault/level``
(shell pattern), e.g. ``--cells 'move/drop/*'``.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from armsight.errors import ConfigError
from armsight.figures import print_figures

RATES = (0.0, 0.1, 0.3)
DELAY_S = 0.2
RESET_S = 2.0
COMMANDS = ("doctor", "move", "run")
# When the one-off faults strike, per command: mid-task, after the arm has been told something.
RESET_WHEN = {"doctor": "read:4", "move": "move:1", "run": "move:2"}
VANISH_WHEN = {"doctor": "read:4", "move": "move:1", "run": "move:2"}
RUN_DURATION_S = 30.0  # wall seconds the run may take (it ends by itself in a few when all goes well)


@dataclass(frozen=True)
class Fault:
    name: str  # drop, corrupt, garbage, delay, reset, vanish
    level: float | None = None  # rate, or seconds

    @property
    def label(self) -> str:
        return self.name if self.level is None else f"{self.name}/{self.level:g}"

    def emulator_flags(self, command: str) -> list[str]:
        if self.name in ("drop", "corrupt", "garbage"):
            return [f"--{self.name}", f"{self.level:g}"]
        if self.name == "delay":
            return ["--delay", f"{self.level:g}"]
        if self.name == "reset":
            return ["--reset", RESET_WHEN[command], "--reset-for", f"{self.level:g}"]
        if self.name == "vanish":
            return ["--vanish", VANISH_WHEN[command]]
        raise ValueError(self.name)


def matrix() -> list[Fault]:
    faults = [Fault(name, rate) for name in ("drop", "corrupt", "garbage") for rate in RATES]
    return faults + [Fault("delay", DELAY_S), Fault("reset", RESET_S), Fault("vanish")]


@dataclass
class Cell:
    command: str
    fault: str
    level: float | None
    result: str = ""
    why: str = ""
    rc: int | None = None
    seconds: float = 0.0
    error: str | None = None  # the command's one-line error, if any
    servos_stopped: bool | None = None
    frames: dict[str, int] = field(default_factory=dict)  # what the emulator saw and did


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    parser.add_argument("--cells", default="*", metavar="PATTERN",
                        help="only the cells whose command/fault/level matches (shell pattern, e.g. 'move/drop/*')")
    parser.add_argument("--timeout", type=float, default=90.0,
                        help="seconds a cell may take before it counts as a hang (default 90)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the emulator's fault dice")


def _armsight(*args: str) -> list[str]:
    return [sys.executable, "-m", "armsight", *args]


def command_line(command: str, port: str, wrist: Path, out: Path) -> list[str]:
    robot = f"board:{port}"
    if command == "doctor":
        return _armsight("robot", "doctor", "--robot", robot)
    if command == "move":
        return _armsight("robot", "move", "--robot", robot, "--pulses", "500,520,210,50,500", "--gripper", "200",
                         "--duration", "1")
    return _armsight("run", "path_planning", "--robot", robot, "--camera", f"file:{wrist}", "--target",
                     "0.15,0.05,0.05,80", "--duration", f"{RUN_DURATION_S:g}", "--out", str(out))


def render_wrist(folder: Path, timeout: float) -> Path:
    """A wrist view of the simulated table (the camera a run needs; path_planning does not look)."""
    snap = folder / "snapshot"
    proc = subprocess.run(_armsight("sim", "snapshot", "--out", str(snap)), capture_output=True, text=True,
                          timeout=timeout)
    if proc.returncode != 0 or not (snap / "wrist.png").is_file():
        raise ConfigError(f"could not render the wrist image: {proc.stderr.strip().splitlines()[-1:]}")
    return snap / "wrist.png"


def read_log(path: Path) -> list[dict[str, Any]]:
    if not path.is_file():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:  # the last line of a killed emulator
            pass
    return out


def servos_stopped(events: list[dict[str, Any]]) -> bool:
    """A stop frame reached the board after the last move (or nothing ever moved)."""
    last_move = last_stop = -1
    for i, e in enumerate(events):
        if e.get("event") == "rx" and e.get("cmd") == "ServoMove":
            last_move = i
        elif e.get("event") == "rx" and e.get("cmd") == "ServoStop":
            last_stop = i
    return last_move < 0 or last_stop > last_move


def classify(cell: Cell, *, timed_out: bool, stderr: str, summary: dict[str, Any] | None, vanished: bool,
             stopped: bool) -> None:
    """Fill ``result`` and ``why`` from how the command ended."""
    errors = [line for line in stderr.splitlines() if line.startswith("armsight: error:")]
    cell.error = errors[-1][len("armsight: error: "):] if errors else None
    cell.servos_stopped = None if vanished else stopped
    if timed_out:
        cell.result, cell.why = "failed", "hang: the timeout ended it"
    elif "Traceback (most recent call last)" in stderr:
        cell.result, cell.why = "failed", "a traceback"
    elif not vanished and not stopped:
        cell.result, cell.why = "failed", "the servos were not stopped"
    elif cell.rc == 0 and (cell.command != "run" or (summary or {}).get("ended") == "done"):
        cell.result, cell.why = "completed", ""
    elif cell.rc == 2 and len(errors) == 1:
        cell.result, cell.why = "stopped", "one-line error"
    elif cell.command == "run" and cell.rc == 3 and "warning: the run's" in stderr:
        cell.result, cell.why = "stopped", "ran out of time, said so"
    elif cell.command == "doctor" and cell.rc == 1:
        cell.result, cell.why = "stopped", "diagnosis printed"
    else:
        cell.result, cell.why = "failed", f"exit status {cell.rc} without a clear error"


def _start_emulator(flags: list[str], log: Path, seed: int, timeout: float) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-m", "armsight.devices.emulator", "--log", str(log), "--seed",
                             str(seed), "--battery-period", "0.5", *flags],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    port = ""
    deadline = time.monotonic() + timeout
    while not port and time.monotonic() < deadline and proc.poll() is None:
        port = (proc.stdout.readline() if proc.stdout else "").strip()
    if not port:
        proc.kill()
        raise ConfigError("the board emulator did not start")
    return proc, port


def _end(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def run_cell(command: str, fault: Fault, folder: Path, wrist: Path, timeout: float, seed: int) -> Cell:
    cell = Cell(command, fault.name, fault.level)
    tag = f"{command}-{fault.label.replace('/', '-')}"
    log, out = folder / f"{tag}.frames.jsonl", folder / tag
    emulator, port = _start_emulator(fault.emulator_flags(command), log, seed, timeout)
    t0 = time.monotonic()
    timed_out = False
    try:
        proc = subprocess.Popen(command_line(command, port, wrist, out), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, start_new_session=True)
        try:
            _, stderr = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            timed_out = True
            os.killpg(proc.pid, signal.SIGKILL)
            _, stderr = proc.communicate()
        cell.rc = proc.returncode
    finally:
        cell.seconds = round(time.monotonic() - t0, 2)
        _end(emulator)
    events = read_log(log)
    for e in events:
        key = e.get("cmd") if e.get("event") == "rx" else e.get("event")
        if key in ("ServoMove", "ServoStop", "ServoRead", "drop", "corrupt", "garbage", "reset", "vanish", "lost"):
            cell.frames[key] = cell.frames.get(key, 0) + 1
    summary = None
    if (out / "summary.json").is_file():
        summary = json.loads((out / "summary.json").read_text())
    classify(cell, timed_out=timed_out, stderr=stderr, summary=summary,
             vanished=any(e.get("event") == "vanish" for e in events), stopped=servos_stopped(events))
    return cell


def evaluate(cells: str = "*", timeout: float = 90.0, seed: int = 0, folder: Path | None = None,
             progress: Any = None) -> dict[str, Any]:
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="armsight-faults-") as tmp:
        work = Path(folder or tmp)
        wrist: Path | None = None
        results: list[Cell] = []
        for fault in matrix():
            for command in COMMANDS:
                if not fnmatch.fnmatch(f"{command}/{fault.label}", cells):
                    continue
                if command == "run" and wrist is None:
                    wrist = render_wrist(work, timeout)
                cell = run_cell(command, fault, work, wrist or work / "none.png", timeout, seed)
                results.append(cell)
                if progress is not None:
                    progress(cell)
    if not results:
        raise ConfigError("no cell matches", key="--cells", value=cells)
    counts = {r: sum(c.result == r for c in results) for r in ("completed", "stopped", "failed")}
    at_10 = [c for c in results if c.level == 0.1]
    return {"cells": [asdict(c) for c in results], **counts,
            "all_10pct_completed": all(c.result == "completed" for c in at_10) if at_10 else None,
            "seconds": round(time.monotonic() - t0, 1)}


def main(args: argparse.Namespace) -> int:
    if not args.timeout > 0:
        raise ConfigError("must be positive", key="--timeout", value=args.timeout)

    def progress(cell: Cell) -> None:
        level = "" if cell.level is None else f" {cell.level:g}"
        print(f"{cell.command:>6} {cell.fault}{level}: {cell.result} ({cell.seconds:.1f} s"
              f"{', ' + cell.why if cell.why else ''})", file=sys.stderr, flush=True)

    res = evaluate(args.cells, args.timeout, args.seed, progress=progress)
    if args.json:
        print_figures(res, True)
    else:
        print_figures({k: v for k, v in res.items() if k != "cells"}, False)
    return 1 if res["failed"] else 0
