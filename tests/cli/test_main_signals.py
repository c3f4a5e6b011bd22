"""SIGTERM and Ctrl-C under ``armsight``: on the board emulator the servos get a stop frame at once, and the
run still writes a complete summary.json and video (issue 15 items 1 and 2)."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import cv2
import numpy as np
import pytest

from armsight.devices.emulator import BoardEmulator
from armsight.errors import Interrupted, Terminated
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")

# As a terminal would have it: SIGINT raises KeyboardInterrupt (a background job inherits it ignored).
CLI = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
       "from armsight.cli.main import main; sys.exit(main(sys.argv[1:]))")
STOP_DELAYS: list[tuple[str, float]] = []  # (case, seconds from the signal to the stop frame on the wire)


def wait_until(pred, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.01)
    return pred()


class Command:
    """``armsight ARGS`` as a child process, its stdout lines collected as they come."""

    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen([sys.executable, "-c", CLI, *args], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line)

    def saw(self, text: str) -> bool:
        return any(text in line for line in self.lines)

    def finish(self, timeout: float = 120) -> tuple[int, str]:
        try:
            rc = self.proc.wait(timeout=timeout)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
        self._reader.join(5)
        return rc, self.proc.stderr.read()


def frames(log_path):
    return [json.loads(line) for line in log_path.read_text().splitlines() if line.strip()]


def video_frames(path) -> int:
    cap = cv2.VideoCapture(str(path))
    assert cap.isOpened(), f"{path} does not open"
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    return n


@pytest.fixture
def wrist_png(tmp_path):
    path = tmp_path / "wrist.png"
    img = np.full((480, 640, 3), 90, np.uint8)
    cv2.rectangle(img, (300, 200), (340, 240), (0, 0, 200), -1)
    cv2.imwrite(str(path), img)
    return path


@pytest.mark.parametrize("signum,rc,ended", [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")])
def test_a_signal_mid_run_on_the_board_stops_the_servos_and_leaves_a_complete_run(signum, rc, ended, tmp_path,
                                                                                   wrist_png):
    log = tmp_path / "frames.jsonl"
    out = tmp_path / "out"
    with BoardEmulator(battery_period_s=0.2, log_path=log, profile=JETARM) as emu:
        cmd = Command("run", "path_planning", "--robot", f"board:{emu.port}", "--camera", f"file:{wrist_png}",
                      "--target", "0.15,0.05,0.05,80", "--out", str(out), "--video", str(out / "video.mp4"),
                      "--duration", "60")
        # The base's move is on its way once the app says so; the arm move follows.
        assert wait_until(lambda: cmd.saw("base -> "), timeout=120), cmd.finish(1)
        sent = time.time()
        cmd.proc.send_signal(signum)
        code, err = cmd.finish()
        assert wait_until(lambda: any(f["event"] == "rx" and f["cmd"] == "ServoStop" for f in frames(log)), 10)
        # Positions held after the stop: sample the emulator twice.
        held = emu.positions()
        time.sleep(0.05)
        assert emu.positions() == held
    assert code == rc, err
    stops = [f for f in frames(log) if f["event"] == "rx" and f["cmd"] == "ServoStop" and f["t"] >= sent - 1e-3]
    assert stops, "no stop frame after the signal"
    STOP_DELAYS.append((f"board {signal.Signals(signum).name}", stops[0]["t"] - sent))
    print(f"stop frame {stops[0]['t'] - sent:.4f} s after {signal.Signals(signum).name}")
    assert f"{ended}: stopping the servos" in err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ended"] == ended and summary["steps"] == ["base"]
    assert summary["options"]["target"] == "0.15,0.05,0.05,80" and summary["seed"] == 0
    assert summary["video_frames"] > 0 and video_frames(out / "video.mp4") == summary["video_frames"]
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]  # no temporary file left


def test_robot_move_stops_the_servos_on_sigterm(tmp_path):
    log = tmp_path / "frames.jsonl"
    with BoardEmulator(battery_period_s=0.2, log_path=log, profile=JETARM) as emu:
        cmd = Command("robot", "move", "--robot", f"board:{emu.port}", "--pulses", "900,500,500,500,500",
                      "--duration", "20")
        assert wait_until(lambda: any(f["event"] == "rx" and f["cmd"] == "ServoMove" for f in frames(log)), 120)
        sent = time.time()
        cmd.proc.send_signal(signal.SIGTERM)
        code, err = cmd.finish()
        assert wait_until(lambda: any(f["event"] == "rx" and f["cmd"] == "ServoStop" for f in frames(log)), 10)
        p = emu.position(1)
    assert code == 143 and err.strip().splitlines()[-1] == "armsight: terminated"
    stop = next(f for f in frames(log) if f["event"] == "rx" and f["cmd"] == "ServoStop")
    STOP_DELAYS.append(("robot move SIGTERM", stop["t"] - sent))
    print(f"stop frame {stop['t'] - sent:.4f} s after SIGTERM")
    assert 500 < p < 900  # stopped on the way, not carried on to 900


def test_robot_doctor_ends_cleanly_on_sigterm(tmp_path):
    with BoardEmulator(battery_period_s=0.2, profile=JETARM) as emu:
        emu.faults.delay_s = 0.5  # slow replies: the signal comes mid-read
        cmd = Command("robot", "doctor", "--robot", f"board:{emu.port}")
        assert wait_until(lambda: emu.counts["read"] >= 1, 120)
        cmd.proc.send_signal(signal.SIGTERM)
        code, err = cmd.finish()
        assert wait_until(lambda: any(type(c).__name__ == "ServoStop" for c in emu.commands), 10)
    assert code == 143 and "Traceback" not in err


def test_the_cli_turns_signals_into_exceptions_and_restores_the_handlers():
    from armsight.cli.main import signals_unwind

    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    with signals_unwind():
        with pytest.raises(Terminated) as info:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        assert info.value.code == 143
        if before[1] is signal.default_int_handler:
            with pytest.raises(Interrupted):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(5)
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before


def test_robot_doctor_into_a_closed_pipe_ends_quietly():
    """``armsight robot doctor | head -1``: the reader goes away after one line; no BrokenPipeError traceback."""
    with BoardEmulator(battery_period_s=0.2, profile=JETARM) as emu:
        proc = subprocess.Popen([sys.executable, "-c", CLI, "robot", "doctor", "--robot", f"board:{emu.port}"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        first = proc.stdout.readline()
        proc.stdout.close()
        try:
            rc = proc.wait(timeout=120)
        finally:
            if proc.poll() is None:
                proc.kill()
        err = proc.stderr.read()
    assert "controller board" in first
    assert rc == 0, err
    assert "Traceback" not in err and "BrokenPipe" not in err, err
