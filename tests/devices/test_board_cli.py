"""armsight robot doctor / robot move / bench board against the emulator, and the real world's bringup."""

import signal
import subprocess
import sys
import threading
import time

import cv2
import numpy as np
import pytest

from armsight.bench.board import decode_fuzz, fuzz_stream, run
from armsight.bringup.real_world import NoRobotBus
from armsight.bringup.world import WorldOptions, open_world
from armsight.cli.main import main
from armsight.devices.board import BoardServoBus
from armsight.devices.clock import WallClock
from armsight.devices.emulator import BoardEmulator, Trigger
from armsight.devices.protocol import ServoMove, ServoStop
from armsight.errors import ConfigError, DeviceError
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")


def wait_until(pred, timeout=2.0):
    deadline = time.monotonic() + timeout
    while not pred() and time.monotonic() < deadline:
        time.sleep(0.005)
    return pred()


@pytest.fixture
def emu():
    with BoardEmulator(battery_period_s=0.05, profile=JETARM) as e:
        yield e


class LeapingClock:
    """The emulator's ramp clock, 10 s on at every look: each ramp has ended by the next command. `robot move`
    reads back after the move's duration and its --settle on the wall clock, but the emulator starts the ramp
    when its thread gets to the move, which a loaded machine can run late (0.02 s of settle was not enough at
    load 22)."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        self.t += 10.0
        return self.t


def test_doctor_all_good(emu, capsys):
    assert main(["robot", "doctor", "--robot", f"board:{emu.port}"]) == 0
    out = capsys.readouterr().out
    assert "all good" in out
    for sid in (1, 2, 3, 4, 5, 10):
        assert any(line.split()[:1] == [str(sid)] and line.rstrip().endswith("ok") for line in out.splitlines())
    assert "11.80 V" in out and "32 C" in out
    assert wait_until(lambda: len(emu.beeps) == 1)


def test_doctor_says_what_is_wrong(emu, capsys):
    emu.servos[10].voltage_mv = 6100
    emu.servos[3].temperature_c = 76
    emu.servos[2].position = emu.servos[2].target = 950  # beyond j2's limits (pulses 125..875)
    emu.faults.silent_ids = {4}
    assert main(["robot", "doctor", "--robot", f"board:{emu.port}", "--timeout", "0.03"]) == 1
    out = capsys.readouterr().out
    assert "what is wrong:" in out
    assert "servo 4 (j4 wrist pitch) does not answer" in out
    assert "servo 10 (gripper): supply 6.10 V is low" in out
    assert "servo 3 (j3 elbow pitch): 76 C is hot" in out
    assert "servo 2 (j2 shoulder pitch): position 950 is outside the joint's limits (pulses 125..875)" in out
    assert "servo 1 " not in out.split("what is wrong:")[1]


def test_a_missing_port_is_one_line_and_status_2(capsys):
    for cmd in (["robot", "doctor", "--robot", "board:/dev/nonexistent-rrc"],
                ["robot", "move", "--robot", "board:/dev/nonexistent-rrc", "--pulses", "500,500,500,500,500",
                 "--duration", "1"]):
        assert main(cmd) == 2
        err = capsys.readouterr().err
        assert err.startswith("armsight: error: controller board not found: no serial port /dev/nonexistent-rrc")
        assert err.count("\n") == 1


def test_move_sends_one_frame_and_reads_back(capsys):
    with BoardEmulator(battery_period_s=0.05, profile=JETARM, clock=LeapingClock()) as emu:
        argv = ["robot", "move", "--robot", f"board:{emu.port}", "--pulses", "500,520,210,50,500", "--gripper",
                "200", "--duration", "0.1", "--settle", "0.02"]
        assert main(argv) == 0
    out = capsys.readouterr().out
    moves = [c for c in emu.commands if isinstance(c, ServoMove)]
    assert moves == [ServoMove(100, ((1, 500), (2, 520), (3, 210), (4, 50), (5, 500), (10, 200)))]
    rows = {int(line.split()[0]): line.split() for line in out.splitlines()[1:]}
    assert rows[3] == ["3", "500", "210", "210", "+0"] and rows[10] == ["10", "700", "200", "200", "+0"]


def test_move_names_the_servo_that_does_not_answer_the_read_back(emu, capsys):
    def silence_servo_3_once_moved():
        while not any(isinstance(c, ServoMove) for c in emu.commands):
            time.sleep(0.002)
        emu.faults.silent_ids = {3}

    th = threading.Thread(target=silence_servo_3_once_moved, daemon=True)
    th.start()
    argv = ["robot", "move", "--robot", f"board:{emu.port}", "--pulses", "500,500,520,500,500",
            "--duration", "0.05", "--settle", "0", "--timeout", "0.03"]
    assert main(argv) == 2
    th.join(1)
    assert "armsight: error: servo 3 did not answer a position read" in capsys.readouterr().err


def test_move_refuses_pulses_beyond_a_joint_limit_before_connecting(capsys):
    argv = ["robot", "move", "--robot", "board:/dev/nonexistent-rrc", "--pulses", "500,950,210,50,500",
            "--duration", "1"]
    assert main(argv) == 2
    assert "servo 2 (shoulder pitch) takes pulses 125..875 (got 950)" in capsys.readouterr().err
    assert main(argv[:4] + ["--pulses", "1,2,3", "--duration", "1"]) == 2
    assert "expected five integers" in capsys.readouterr().err


def test_bench_board_small():
    result = run(moves=50, reads=20, fuzz_frames=3000, seed=3)
    for key in ("moves_per_s", "read_roundtrip_ms_median", "fuzz_frames", "fuzz_valid_decoded", "fuzz_valid_sent"):
        assert key in result
    assert result["fuzz_frames"] == 3000
    assert result["fuzz_valid_decoded"] == result["fuzz_valid_sent"] > 400
    assert result["moves_per_s"] > 0 and result["read_roundtrip_ms_median"] > 0


def test_the_fuzz_stream_is_only_ambiguous_where_a_garbage_checksum_happens_to_be_right():
    stream, sent, removed = fuzz_stream(20_000, seed=1)
    got = decode_fuzz(stream, through_pty=False)
    assert got["decoded"] == sent
    assert got["stats"].crc_errors > 1000  # plenty of swallowing headers were resolved by resynchronising
    assert removed < got["stats"].crc_errors / 100  # ~1 in 256 of the headers that reach a valid frame


def test_the_real_world_on_the_emulator_with_a_file_camera(emu, tmp_path):
    img = tmp_path / "table.png"
    cv2.imwrite(str(img), np.zeros((480, 640, 3), np.uint8))
    world = open_world(WorldOptions(robot=f"board:{emu.port}", camera=f"file:{img}", profile=JETARM))
    try:
        assert isinstance(world.bus, BoardServoBus) and not world.is_sim
        assert isinstance(world.clock, WallClock)
        assert world.camera_info.fx == 450.0
        assert world.bus.read_positions([1, 10]) == {1: 500, 10: 700}
        frame = world.camera.read()
        assert frame.image.shape == (480, 640, 3) and abs(frame.stamp - world.clock.now()) < 1.0
    finally:
        world.close()
    assert world.bus.closed
    assert wait_until(lambda: any(isinstance(c, ServoStop) for c in emu.commands))


def test_robot_none_refuses_to_move_and_a_real_world_needs_a_camera(tmp_path):
    img = tmp_path / "x.png"
    cv2.imwrite(str(img), np.zeros((48, 64, 3), np.uint8))
    world = open_world(WorldOptions(robot="none", camera=f"file:{img}", profile=JETARM))
    assert isinstance(world.bus, NoRobotBus)
    with pytest.raises(DeviceError, match=r"no arm is connected \(--robot none\)"):
        world.bus.move(1.0, [(1, 500)])
    with pytest.raises(DeviceError):
        world.bus.read_positions([1])
    world.close()
    with pytest.raises(ConfigError, match="the real arm needs a camera"):
        open_world(WorldOptions(robot="board:/dev/rrc", profile=JETARM))


def test_ctrl_c_during_robot_move_stops_the_servos(emu):
    # As a terminal's Ctrl-C would: SIGINT to the command while the arm is on its way.
    code = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from armsight.cli.main import main; sys.exit(main(sys.argv[1:]))")
    proc = subprocess.Popen([sys.executable, "-c", code, "robot", "move", "--robot", f"board:{emu.port}",
                             "--pulses", "900,500,500,500,500", "--duration", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_until(lambda: any(isinstance(c, ServoMove) for c in emu.commands), timeout=20)
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=10) == 130
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert "stopping the servos" in proc.stderr.read()
    assert wait_until(lambda: any(isinstance(c, ServoStop) for c in emu.commands))
    p = emu.position(1)
    time.sleep(0.1)
    assert emu.position(1) == p and 520 < p < 900


# --- issue 15 items 14 and 15 ------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5, 6])
def test_move_succeeds_at_twenty_percent_dropped_and_ten_percent_corrupted_replies(seed, capsys):
    with BoardEmulator(battery_period_s=0.2, seed=seed, profile=JETARM, clock=LeapingClock()) as emu:
        emu.faults.drop_rate, emu.faults.corrupt_rate = 0.2, 0.1
        argv = ["robot", "move", "--robot", f"board:{emu.port}", "--pulses", "500,520,210,50,500", "--gripper",
                "200", "--duration", "0.1", "--settle", "0.02"]
        assert main(argv) == 0, capsys.readouterr().err
        assert emu.replies_dropped + emu.replies_corrupted > 0


def test_doctor_blames_the_link_for_dropped_replies_not_the_servo_cable(capsys):
    with BoardEmulator(battery_period_s=0.02, profile=JETARM) as emu:
        emu.faults.drop_rate = 1.0
        assert main(["robot", "doctor", "--robot", f"board:{emu.port}", "--servos", "1", "--timeout", "0.02"]) == 1
    out = capsys.readouterr().out
    assert "servo 1 (j1 base yaw) does not answer: its replies were lost or garbled on the USB link" in out
    assert "check its cable" not in out


def test_move_notices_a_vanished_port_at_once(capsys):
    with BoardEmulator(battery_period_s=None, profile=JETARM) as emu:
        emu.faults.vanish_when = Trigger("move", 1)
        result = {}
        argv = ["robot", "move", "--robot", f"board:{emu.port}", "--pulses", "900,500,500,500,500",
                "--duration", "30"]
        th = threading.Thread(target=lambda: result.setdefault("rc", main(argv)), daemon=True)
        th.start()
        th.join(timeout=20)  # a move that sleeps through its 30 s notices only at the read-back
        assert not th.is_alive()
    assert result["rc"] == 2
    err = capsys.readouterr().err
    assert err.startswith("armsight: error: controller board on ") and "(the device is gone); unplugged?" in err
    assert err.count("\n") == 1
