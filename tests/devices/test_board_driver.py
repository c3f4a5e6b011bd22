"""The board driver against the board emulator, over a pseudo-terminal."""

import logging
import os
import signal
import threading
import time
from functools import partial

import pytest

from armsight.devices.board import BoardServoBus, ServoNoAnswer, open_board
from armsight.devices.emulator import BoardEmulator, Trigger
from armsight.devices.protocol import Buzzer, ServoMove, ServoStop
from armsight.errors import ConfigError, DeviceError
from armsight.robot.profile_registry import get_profile
from armsight.robot.servo_bus import ServoBus

JETARM = get_profile("jetarm")
IDS = JETARM.all_servo_ids
Bus = partial(BoardServoBus, servo_ids=IDS)  # the driver on the JetArm's servos


class ManualClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def wait_until(pred, timeout=2.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.005)
    return pred()


@pytest.fixture
def emu():
    with BoardEmulator(battery_period_s=None, profile=JETARM) as e:
        yield e


@pytest.fixture
def bus(emu):
    with BoardServoBus(emu.port, read_timeout_s=0.05, retries=1, handle_sigint=False, servo_ids=IDS) as b:
        yield b


def test_it_is_a_servo_bus(bus):
    assert isinstance(bus, ServoBus)


def test_a_move_ramps_over_its_duration_and_reads_back():
    clock = ManualClock()
    with BoardEmulator(clock=clock, battery_period_s=None, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.2, handle_sigint=False) as bus:
        assert bus.read_positions([1, 2]) == {1: 500, 2: 500}
        bus.move(2.0, [(1, 900), (2, 100)])
        assert bus.read_positions([1, 2]) == {1: 500, 2: 500}  # answered after the move was applied
        seen = []
        for dt in (0.5, 0.5, 0.5, 0.5, 0.5):
            clock.t += dt
            seen.append(bus.read_positions([1, 2]))
        expected = [(600, 400), (700, 300), (800, 200), (900, 100), (900, 100)]
        for got, (p1, p2) in zip(seen, expected, strict=True):
            assert abs(got[1] - p1) <= 2 and abs(got[2] - p2) <= 2


def test_a_real_time_ramp_moves_steadily_and_arrives(emu, bus):
    bus.move(0.25, [(1, 800)])
    t0 = time.monotonic()
    trace = []
    while time.monotonic() - t0 < 0.4:
        trace.append(bus.read_position(1))
        time.sleep(0.02)
    assert trace == sorted(trace)
    assert any(520 < p < 780 for p in trace)  # seen on the way, not only at the ends
    assert abs(trace[-1] - 800) <= 2


def test_the_vendor_clamps_apply_and_are_logged(emu, bus, caplog):
    with caplog.at_level(logging.WARNING, logger="armsight.devices.board"):
        bus.move(45.0, [(1, 1500), (2, -20), (3, 400)])
        bus.move(0.001, [(3, 410)])
    bus.read_position(3)  # the emulator has handled both moves
    moves = [c for c in emu.commands if isinstance(c, ServoMove)]
    assert moves == [ServoMove(30_000, ((1, 1000), (2, 0), (3, 400))), ServoMove(20, ((3, 410),))]
    text = caplog.text
    assert "move duration 45.000 s clamped to 30.00 s" in text
    assert "servo 1: pulse 1500 clamped to 1000" in text
    assert "servo 2: pulse -20 clamped to 0" in text
    assert "move duration 0.001 s clamped to 0.02 s" in text
    assert "servo 3" not in text


def test_no_clamp_no_warning(emu, bus, caplog):
    with caplog.at_level(logging.WARNING, logger="armsight.devices.board"):
        bus.move(1.0, [(1, 0), (2, 1000)])
        bus.move(0.02, [(1, 10)])
        bus.move(30.0, [(1, 10)])
    assert caplog.text == ""


def test_bad_move_input_is_refused(bus):
    with pytest.raises(ConfigError, match="finite"):
        bus.move(float("nan"), [(1, 500)])
    with pytest.raises(ConfigError, match="pulse of servo 1 must be a number"):
        bus.move(1.0, [(1, "x")])


def test_a_dropped_reply_times_out_with_a_clear_error_and_the_next_read_works(emu):
    with Bus(emu.port, read_timeout_s=0.05, retries=0, silence_grace_s=0, handle_sigint=False) as bus:
        emu.faults.drop_next = 1
        t0 = time.monotonic()
        with pytest.raises(ServoNoAnswer, match=r"servo 3 did not answer a position read .*: the board sent nothing "
                                                r"at all for .* \(1 try\)") as info:
            bus.read_position(3)
        assert time.monotonic() - t0 >= 0.05
        assert info.value.servo_id == 3 and isinstance(info.value, DeviceError)
        assert bus.read_position(3) == 500
        assert bus.stats.timeouts == 1


def test_a_read_the_machine_did_not_run_for_a_while_still_gets_its_retries(emu):
    # The read's budget is what its tries waited for the board, not the wall's time: a thread descheduled past
    # the whole budget (a loaded machine) after a try that got no reply still asks again.
    with Bus(emu.port, read_timeout_s=0.05, retries=2, silence_grace_s=0, handle_sigint=False) as bus:
        emu.faults.drop_next = 1
        real, stalled = bus._await, []

        def starved(key, call, deadline, flush=True):
            got = real(key, call, deadline, flush)
            if key is not None and not stalled:
                stalled.append(True)
                time.sleep(1.5)  # longer than the read's budget (1 s)
            return got

        bus._await = starved
        assert bus.read_position(3) == 500
        assert bus.stats.retries == 1 and stalled


def test_retries_ride_over_dropped_and_corrupted_replies(emu, bus):
    emu.faults.drop_next = 1
    assert bus.read_position(2) == 500
    emu.faults.corrupt_next = 1
    assert bus.read_position(2) == 500
    assert bus.stats.retries == 2
    assert bus.decoder.stats.crc_errors == 1


def test_a_slow_reply_within_the_timeout_is_fine_and_a_late_one_is_set_aside(emu):
    with Bus(emu.port, read_timeout_s=0.1, retries=0, silence_grace_s=0, handle_sigint=False) as bus:
        emu.faults.delay_s = 0.03
        assert bus.read_position(1) == 500
        emu.faults.delay_s = 0.2
        with pytest.raises(ServoNoAnswer):
            bus.read_position(1)
        emu.faults.delay_s = 0.0
        time.sleep(0.25)  # the late reply arrives meanwhile
        assert bus.read_voltage(1) == 11.8
        assert bus.stats.stale_replies == 1


def test_garbage_before_replies_does_not_lose_them(emu):
    emu.faults.garbage_rate = 1.0
    with Bus(emu.port, read_timeout_s=0.03, retries=2, handle_sigint=False) as bus:
        assert [bus.read_position(1) for _ in range(40)] == [500] * 40


def test_a_servo_missing_from_the_bus_is_named(bus):
    with pytest.raises(ServoNoAnswer, match="servo 7 did not answer a temperature read .*status -1"):
        bus.read_temperature(7)


def test_a_missing_servo_is_named_when_the_board_was_silent_first():
    # The board says nothing for longer than the read's tries (a reset, or a starved emulator), then answers
    # status -1: the servo is named, not the link.
    with BoardEmulator(battery_period_s=None, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.05, retries=1, silence_grace_s=3.0, handle_sigint=False) as bus:
        emu.reset(0.5)
        with pytest.raises(ServoNoAnswer, match="servo 7 did not answer a temperature read .*status -1") as info:
            bus.read_temperature(7)
        assert info.value.kind == "servo" and "connected and powered" in str(info.value)


def test_a_write_the_machine_was_slow_to_finish_is_no_failure(emu, bus, monkeypatch):
    # pyserial judges its write timeout on the clock after os.write returned: a process descheduled that long
    # (a loaded machine) got "Write timeout" for bytes that had all gone out. Its clock here jumps 5 s a look.
    import serial.serialutil

    t = [0.0]

    def jumping() -> float:
        t[0] += 5.0
        return t[0]

    monkeypatch.setattr(serial.serialutil.Timeout, "TIME", staticmethod(jumping))
    bus.move(0.02, [(1, 600)])
    bus.beep()
    assert wait_until(lambda: emu.position(1) == 600 and len(emu.beeps) == 1)


def test_a_port_that_takes_no_byte_is_a_write_failure():
    emu = BoardEmulator(battery_period_s=None, profile=JETARM)  # not started: nobody reads the line
    try:
        with Bus(emu.port, handle_sigint=False, stop_on_close=False) as bus:
            with pytest.raises(DeviceError, match=r"write failed \(the port took no byte for 1 s\)"):
                for _ in range(10_000):  # the pty takes some 1600 of them (20 kB)
                    bus.beep()
    finally:
        emu.close()


def test_voltage_temperature_battery_and_beep():
    with BoardEmulator(battery_period_s=0.02, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.05, handle_sigint=False) as bus:
        emu.servos[10].voltage_mv = 7400
        emu.servos[4].temperature_c = 71
        assert bus.read_voltage(10) == pytest.approx(7.4)
        assert bus.read_temperature(4) == 71
        bus.beep()
        assert wait_until(lambda: len(emu.beeps) == 1)
        assert emu.beeps == [Buzzer(1900, 50, 10, 1)]
        assert wait_until(lambda: (bus.read_position(1), bus.battery_mv)[1] == 12_100)


def test_torque_offset_limits_and_id():
    # The ramps run on a manual clock: what a read sees cannot depend on how the machine schedules the threads.
    clock = ManualClock()
    with BoardEmulator(clock=clock, battery_period_s=None, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.2, handle_sigint=False) as bus:
        bus.move(1.0, [(5, 900)])
        assert bus.read_position(5) == 500  # answered after the move was applied
        clock.t += 0.25
        bus.set_torque(5, False)
        p = bus.read_position(5)
        clock.t += 0.5
        assert bus.read_position(5) == p == 600  # limp: stopped where it was
        bus.set_offset(2, -12)
        assert bus.read_offset(2) == -12
        bus.save_offset(2)
        bus.set_angle_limits(1, 200, 800)
        assert bus.read_angle_limits(1) == (200, 800)
        bus.move(0.02, [(1, 950)])  # 300 pulses: the servo's top speed (1250 pulses/s) makes it 0.24 s
        assert bus.read_position(1) == 500
        clock.t += 0.1
        assert 550 < bus.read_position(1) < 800
        clock.t += 0.2
        assert bus.read_position(1) == 800  # held at the limit
        assert emu.position(1) == 800


def test_write_and_read_id_of_a_lone_servo():
    with BoardEmulator([1], battery_period_s=None, profile=JETARM) as emu, \
            BoardServoBus(emu.port, servo_ids=[1], read_timeout_s=0.05, handle_sigint=False) as bus:
        assert bus.read_id() == 1
        bus.write_id(254, 6)
        assert bus.read_id() == 6
        assert bus.read_position(6) == 500


def test_leaving_the_with_block_stops_the_servos():
    clock = ManualClock()
    with BoardEmulator(clock=clock, battery_period_s=None, profile=JETARM) as emu:
        with BoardServoBus(emu.port, handle_sigint=False, servo_ids=IDS) as bus:
            bus.move(1.0, [(1, 900)])
            assert bus.read_position(1) == 500  # the move is under way on the emulator's clock
            clock.t += 0.25
        assert wait_until(lambda: any(isinstance(c, ServoStop) for c in emu.commands))
        p = emu.position(1)
        clock.t += 0.5
        assert emu.position(1) == p == 600
        assert bus.closed
        with pytest.raises(DeviceError, match="closed"):
            bus.move(1.0, [(1, 500)])
        bus.close()  # twice is fine


def test_ctrl_c_stops_the_servos():
    # Ctrl-C's default, whatever this run was started with: a job started in the background by a shell without
    # job control ignores SIGINT, and the bus rightly leaves an ignored signal ignored.
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _ctrl_c_stops_the_servos()
    finally:
        signal.signal(signal.SIGINT, inherited)


def _ctrl_c_stops_the_servos():
    before = signal.getsignal(signal.SIGINT)
    clock = ManualClock()
    with BoardEmulator(clock=clock, battery_period_s=None, profile=JETARM) as emu:
        bus = BoardServoBus(emu.port, read_timeout_s=0.2, servo_ids=IDS)
        try:
            assert signal.getsignal(signal.SIGINT) == bus._on_sigint
            bus.move(1.0, [(1, 900), (2, 100)])
            assert bus.read_positions([1, 2]) == {1: 500, 2: 500}  # the move is under way on the emulator's clock
            clock.t += 0.25
            with pytest.raises(KeyboardInterrupt):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(2.0)  # the handler runs here and raises
            assert wait_until(lambda: any(isinstance(c, ServoStop) for c in emu.commands))
            stopped = bus.read_positions([1, 2])
            clock.t += 0.5
            assert bus.read_positions([1, 2]) == stopped == {1: 600, 2: 400}
        finally:
            bus.close()
    assert signal.getsignal(signal.SIGINT) == before


def test_a_missing_port_is_one_clear_error():
    with pytest.raises(DeviceError, match="controller board not found: no serial port /dev/nonexistent-rrc") as info:
        BoardServoBus("/dev/nonexistent-rrc", servo_ids=IDS)
    assert "\n" not in str(info.value)
    with pytest.raises(ConfigError, match="give the board's serial port"):
        open_board("board:", servo_ids=IDS)


def test_open_board_parses_the_spec(emu):
    with open_board(f"board:{emu.port}", handle_sigint=False, servo_ids=IDS) as bus:
        assert bus.port == emu.port
        assert bus.read_position(1) == 500


# --- issue 15: stale replies, retries, what the error names, resets, a vanished port ----------------------

def test_a_late_answer_to_an_earlier_read_is_not_taken_for_the_next_one():
    # Replies later than the read timeout: the first read is answered by its first try's late reply, and
    # its retry's reply (the pre-move 500) is still on its way when the next read asks.
    clock = ManualClock()
    with BoardEmulator(clock=clock, battery_period_s=None, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.1, retries=1, silence_grace_s=0, handle_sigint=False) as bus:
        emu.faults.delay_s = 0.2
        assert bus.read_position(1) == 500
        bus.move(0.02, [(1, 800)])
        assert wait_until(lambda: any(isinstance(c, ServoMove) for c in emu.commands))
        clock.t += 1.0
        assert bus.read_position(1) == 800
        # The retry's reply was thrown away; a thread the machine did not run until the first try's late reply
        # had come (load 21) took that one and sent no retry.
        assert bus.stats.stale_replies >= 1 or bus.stats.retries == 0


def test_replies_are_matched_to_requests_when_they_come_late_every_time():
    clock = ManualClock()
    with BoardEmulator(clock=clock, battery_period_s=None, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.05, silence_grace_s=0, handle_sigint=False) as bus:
        emu.faults.delay_s = 0.12
        for n, target in enumerate((600, 700, 300, 900), 1):
            bus.move(0.02, [(2, target)])
            assert wait_until(lambda n=n: sum(isinstance(c, ServoMove) for c in emu.commands) == n)
            clock.t += 1.0
            assert bus.read_position(2) == target


def test_twenty_percent_dropped_and_ten_percent_corrupted_replies_are_ridden_over():
    with BoardEmulator(battery_period_s=0.2, seed=7, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.05, handle_sigint=False) as bus:
        emu.faults.drop_rate, emu.faults.corrupt_rate = 0.2, 0.1
        got = [bus.read_positions([1, 2, 3, 4, 5, 10]) for _ in range(10)]
    assert got == [{1: 500, 2: 500, 3: 500, 4: 500, 5: 500, 10: 700}] * 10
    assert emu.replies_dropped > 0 and bus.decoder.stats.crc_errors > 0 and bus.stats.retries > 0


def test_a_bad_checksum_is_asked_again_at_once_and_named_when_it_never_comes_right():
    with BoardEmulator(battery_period_s=0.05, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.05, retries=3, handle_sigint=False) as bus:
        emu.faults.corrupt_rate = 1.0
        with pytest.raises(ServoNoAnswer, match=r"servo 2 did not answer a position read .*bad CRC.*USB link") as info:
            bus.read_position(2)
        assert info.value.kind == "link" and "connected and powered" not in str(info.value)
        assert info.value.tries == 4


def test_dropped_replies_blame_the_link_not_the_servo():
    # Battery reports far more often than a try lasts: every try sees the board alive (a loaded machine
    # could otherwise starve a short window of any byte, and the try would count as silent).
    with BoardEmulator(battery_period_s=0.01, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.2, retries=2, handle_sigint=False) as bus:
        emu.faults.drop_rate = 1.0
        # How many tries saw no byte at all depends on how the machine ran the emulator's thread (at load 22 two
        # of three did once): what is judged is that the link is blamed.
        with pytest.raises(ServoNoAnswer, match=r"no valid reply .*seen: .*dropped") as info:
            bus.read_position(4)
        assert info.value.kind == "link" and "cable" in str(info.value) and "servo's fault" in str(info.value)


def test_garbage_is_counted_in_the_error():
    with BoardEmulator(battery_period_s=0.01, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.2, retries=1, handle_sigint=False) as bus:
        emu.faults.drop_rate, emu.faults.garbage_rate = 1.0, 1.0
        emu.faults.drop_rate = 0.0
        emu.faults.corrupt_rate = 1.0
        with pytest.raises(ServoNoAnswer, match=r"garbage bytes"):
            bus.read_position(1)


def test_a_silent_board_is_named_as_such_and_a_missing_servo_as_the_servo():
    with BoardEmulator(battery_period_s=None, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.03, retries=1, silence_grace_s=0, handle_sigint=False) as bus:
        emu.faults.drop_rate = 1.0
        with pytest.raises(ServoNoAnswer, match="the board sent nothing at all") as info:
            bus.read_position(1)
        assert info.value.kind == "silent"
        emu.faults.drop_rate = 0.0
        bus.silence_grace_s = 3.0  # an emulator the machine did not run for the two tries' 75 ms is waited for
        with pytest.raises(ServoNoAnswer, match="status -1.*is it connected and powered") as info:
            bus.read_position(7)
        assert info.value.kind == "servo"


def test_a_board_reset_is_ridden_out_and_the_move_it_swallowed_is_sent_again():
    # The reset ends once the bus has begun to wait for the board (it reopens the port), not after a set time: a
    # reset of 1.5 s was over once (load 22) before a thread the machine had not run asked anything.
    with BoardEmulator(battery_period_s=0.1, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.05, silence_grace_s=60.0, handle_sigint=False) as bus:
        emu.faults.reset_when, emu.faults.reset_for_s = Trigger("move", 1), 600.0
        reopen = bus._reopen

        def reopen_and_end_the_reset() -> None:
            reopen()
            emu.end_reset()

        bus._reopen = reopen_and_end_the_reset
        bus.move(0.02, [(1, 600)])
        assert wait_until(lambda: emu.resets == 1, timeout=60)
        bus.move(0.1, [(1, 700)])  # lost: the board is resetting
        assert bus.read_position(2) == 500  # waits for the board to come back
        assert bus.stats.silences_ridden == 1 and bus.stats.resent_moves == 1
        assert wait_until(lambda: emu.position(1) == 700, timeout=60)
        assert bus.read_position(1) == 700


def test_a_board_that_stays_silent_beyond_the_grace_is_an_error_naming_the_board():
    with BoardEmulator(battery_period_s=0.05, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.05, silence_grace_s=0.5, handle_sigint=False) as bus:
        emu.reset(30.0)
        with pytest.raises(ServoNoAnswer, match="the board sent nothing at all") as info:
            bus.read_position(1)
        assert info.value.kind == "silent"


def test_a_vanished_port_ends_a_wait_at_once_with_one_line():
    with BoardEmulator(battery_period_s=None, profile=JETARM) as emu, \
            Bus(emu.port, read_timeout_s=0.05, handle_sigint=False) as bus:
        bus.move(1.0, [(1, 900)])
        threading.Timer(0.2, emu.vanish).start()
        with pytest.raises(DeviceError, match=r"read failed \(the device is gone\); unplugged\?") as info:
            bus.wait(60.0)  # a sleep would sit out the whole minute
        assert "\n" not in str(info.value)
        with pytest.raises(DeviceError, match="failed"):
            bus.move(1.0, [(1, 500)])
