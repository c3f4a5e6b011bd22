"""The board emulator on its own: the ramp model, what it makes of bad input, its command line."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from armsight.devices.board import BoardServoBus, ServoNoAnswer
from armsight.devices.emulator import BoardEmulator, VirtualServo
from armsight.devices.protocol import ServoMove, ServoRead, Sub, encode_frame
from armsight.errors import DeviceError
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")
IDS = JETARM.all_servo_ids


def test_a_virtual_servo_ramps_linearly_from_where_it_is():
    s = VirtualServo(1, position=500)
    s.move(900, 2.0, t=10.0)
    assert [s.position_at(t) for t in (9.0, 10.0, 11.0, 12.0, 13.0)] == [500, 500, 700, 900, 900]
    s.move(500, 1.0, t=11.0)  # a new move mid-ramp starts from where the servo is (700)
    assert s.position_at(11.5) == pytest.approx(600)
    s.hold(11.5)
    assert s.position_at(20.0) == pytest.approx(600)


def test_the_top_speed_caps_a_short_move():
    s = VirtualServo(1, position=0)
    s.move(1000, 0.02, t=0.0, max_speed_pulse_per_s=1250.0)
    assert s.position_at(0.4) == pytest.approx(500)
    assert s.position_at(0.8) == 1000


def test_the_emulator_ignores_garbage_and_nonsense_and_keeps_answering():
    t = [0.0]
    with BoardEmulator(clock=lambda: t[0], battery_period_s=None, profile=JETARM) as emu, \
            BoardServoBus(emu.port, read_timeout_s=0.1, handle_sigint=False, servo_ids=IDS) as bus:
        bus._ser.write(b"\x00\xaa\x55\x05\x40garbage" + encode_frame(5, b"\x7f\x01") + encode_frame(5, b""))
        bus._ser.write(ServoMove(1000, ((1, 800),)).encode()[:-1] + b"\x00")  # bad checksum
        assert bus.read_position(1) == 500
        assert emu.bad_commands == 2
        assert emu.decoder.stats.crc_errors >= 1
        assert ServoRead(Sub.READ_POSITION, 1) in emu.commands
        assert not any(isinstance(c, ServoMove) for c in emu.commands)


def test_python_dash_m_prints_its_port_and_serves_until_ctrl_c():
    # Ctrl-C as a terminal sends it, whatever this run was started with (a job started in the background by a
    # shell without job control ignores SIGINT, and its children inherit that).
    proc = subprocess.Popen([sys.executable, "-m", "armsight.devices.emulator", "--servos", "1,2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        port = proc.stdout.readline().strip()
        assert port.startswith("/dev/pts/") and os.path.exists(port)
        with BoardServoBus(port, servo_ids=[1, 2], read_timeout_s=0.2, handle_sigint=False) as bus:
            assert bus.read_positions([1, 2]) == {1: 500, 2: 500}
            bus.move(0.1, [(2, 600)])
            # the emulator ramps on its own wall clock: a starved emulator may answer mid-ramp, but it arrives
            assert wait_until(lambda: bus.read_position(2) == 600, timeout=10)
        proc.send_signal(signal.SIGINT)
        # Only a bound for a hang: exiting took over 5 s at load 20 (the interpreter's shutdown, starved)
        assert proc.wait(timeout=60) == 0
        assert f"armsight robot doctor --robot board:{port}" in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def wait_until(pred, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.01)
    return pred()


def _start_emulator(*flags):
    proc = subprocess.Popen([sys.executable, "-m", "armsight.devices.emulator", *flags],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, proc.stdout.readline().strip()


def _log_events(path):
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def test_the_command_line_injects_faults_and_logs_frames_with_servo_state(tmp_path):
    log = tmp_path / "frames.jsonl"
    proc, port = _start_emulator("--servos", "1,2", "--drop", "1.0", "--battery-period", "0", "--log", str(log))
    try:
        with BoardServoBus(port, servo_ids=[1, 2], read_timeout_s=0.02, retries=1, silence_grace_s=0,
                           handle_sigint=False) as bus:
            bus.move(0.05, [(2, 600)])
            with pytest.raises(ServoNoAnswer):
                bus.read_position(1)
        assert wait_until(lambda: '"ServoStop"' in log.read_text(), 20)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    events = _log_events(log)
    kinds = [e["event"] for e in events]
    assert kinds[0] == "start" and kinds[-1] == "exit"
    rx = [e for e in events if e["event"] == "rx"]
    assert [e["cmd"] for e in rx] == ["ServoMove", "ServoRead", "ServoRead", "ServoStop"]
    assert kinds.count("drop") == 2
    assert all(isinstance(e["t"], float) and set(e["servos"]) == {"1", "2"} for e in rx)
    assert 500 <= rx[-1]["servos"]["2"] <= 600 and events[-1]["servos"] == rx[-1]["servos"]  # held at the stop


def test_the_command_line_resets_the_board_and_vanishes_the_port(tmp_path):
    log = tmp_path / "frames.jsonl"
    proc, port = _start_emulator("--servos", "1", "--reset", "read:1", "--reset-for", "1.5", "--vanish", "read:3",
                                 "--log", str(log))
    try:
        with BoardServoBus(port, servo_ids=[1], read_timeout_s=0.05, handle_sigint=False) as bus:
            assert bus.read_position(1) == 500  # answered, then the board resets
            assert bus.read_position(1) == 500  # ridden out
            assert bus.stats.silences_ridden == 1
            with pytest.raises(DeviceError):
                bus.read_position(1)  # the third read is handled, then the port is gone
                bus.read_position(1)
        assert not os.path.exists(port)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=10)
    kinds = [e["event"] for e in _log_events(log)]
    assert "reset" in kinds and "reset-done" in kinds and "vanish" in kinds
    assert kinds.index("reset") < kinds.index("reset-done") < kinds.index("vanish")


def test_bad_fault_flags_are_refused():
    for flags in (["--drop", "2"], ["--reset", "soon"], ["--delay", "-1"], ["--vanish", "move:1.5"]):
        proc = subprocess.run([sys.executable, "-m", "armsight.devices.emulator", *flags], capture_output=True,
                              text=True, timeout=60)
        assert proc.returncode == 2 and "error:" in proc.stderr
