"""The board emulator on its own: the ramp model, what it makes of bad input, its command line."""

import os
import signal
import subprocess
import sys
import time

import pytest

from armsight.devices.board import BoardServoBus
from armsight.devices.emulator import BoardEmulator, VirtualServo
from armsight.devices.protocol import ServoMove, ServoRead, Sub, encode_frame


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
    with BoardEmulator(clock=lambda: t[0], battery_period_s=None) as emu, \
            BoardServoBus(emu.port, read_timeout_s=0.1, handle_sigint=False) as bus:
        bus._ser.write(b"\x00\xaa\x55\x05\x40garbage" + encode_frame(5, b"\x7f\x01") + encode_frame(5, b""))
        bus._ser.write(ServoMove(1000, ((1, 800),)).encode()[:-1] + b"\x00")  # bad checksum
        assert bus.read_position(1) == 500
        assert emu.bad_commands == 2
        assert emu.decoder.stats.crc_errors >= 1
        assert ServoRead(Sub.READ_POSITION, 1) in emu.commands
        assert not any(isinstance(c, ServoMove) for c in emu.commands)


def test_python_dash_m_prints_its_port_and_serves_until_ctrl_c():
    proc = subprocess.Popen([sys.executable, "-m", "armsight.devices.emulator", "--servos", "1,2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = proc.stdout.readline().strip()
        assert port.startswith("/dev/pts/") and os.path.exists(port)
        with BoardServoBus(port, servo_ids=[1, 2], read_timeout_s=0.2, handle_sigint=False) as bus:
            assert bus.read_positions([1, 2]) == {1: 500, 2: 500}
            bus.move(0.1, [(2, 600)])
            time.sleep(0.2)
            assert bus.read_position(2) == 600
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=5) == 0
        assert f"armsight robot doctor --robot board:{port}" in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
