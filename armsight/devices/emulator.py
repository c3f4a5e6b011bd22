"""A fake controller board on a pseudo-terminal, to test the driver (and try the tools) without the arm.

The emulator opens a pty pair (:func:`os.openpty`): it holds the master side and the driver opens the slave
path (``/dev/pts/N``) as if it were ``/dev/rrc``. It decodes the protocol with the same
:class:`~armsight.devices.protocol.FrameDecoder`, moves virtual servos along linear ramps (from where a servo
is to its target over the move's duration, no faster than the profile's top speed: the simulator's model),
answers reads, records beeps and blinks, sends a battery report now and then, and can inject faults into its
replies: dropped, corrupted, late, or preceded by garbage, a board reset (silent for a while, everything it
is sent meanwhile lost) and a port that vanishes for good (:class:`Faults`). A header whose frame stops
arriving (the line goes quiet for :data:`IDLE_FLUSH_S`) is taken for noise and the bytes after it are decoded.
With ``log_path`` every frame it receives and every reply it sends or spoils is a JSON line with the wall
time (``t``, :func:`time.time`) and the servos' positions, for tests that measure what reached the arm when.

In tests it runs in a thread::

    with BoardEmulator(profile=profile) as emu:
        bus = BoardServoBus(emu.port, servo_ids=profile.all_servo_ids)

From a shell, ``python -m armsight.devices.emulator`` prints its port and serves until Ctrl-C or SIGTERM;
``--help`` lists the faults (``--drop 0.2 --corrupt 0.1 --garbage 0.1 --delay 0.2 --reset move:1
--reset-for 2 --vanish move:1 --log frames.jsonl``).
"""

from __future__ import annotations

import argparse
import heapq
import json
import logging
import os
import random
import select
import signal
import sys
import threading
import time
import tty
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from armsight.devices import protocol as proto
from armsight.devices.protocol import BROADCAST_ID, Buzzer, Command, FrameDecoder, Led, Packet, ServoRead, Sub
from armsight.errors import ConfigError
from armsight.robot.profile import RobotProfile
from armsight.robot.profile_registry import DEFAULT_PROFILE, get_profile

log = logging.getLogger(__name__)

STATUS_NO_ANSWER = -1  # what the board reports when the addressed servo did not answer it
IDLE_FLUSH_S = 0.02  # a frame's bytes come back to back; this long a silence inside one means it was noise


@dataclass
class VirtualServo:
    """One bus servo: a linear ramp from where it was to the target over the move's duration."""

    servo_id: int
    position: float = 500.0  # where the current ramp started
    voltage_mv: int = 11_800
    temperature_c: int = 32
    offset: int = 0
    saved_offset: int = 0
    angle_limits: tuple[int, int] = (0, 1000)
    torque: bool = True
    target: float = 500.0
    t0: float = 0.0
    duration_s: float = 0.0

    def __post_init__(self) -> None:
        self.target = self.position

    def position_at(self, t: float) -> float:
        if self.duration_s <= 0 or t >= self.t0 + self.duration_s:
            return self.target
        u = max(0.0, (t - self.t0) / self.duration_s)
        return self.position + (self.target - self.position) * u

    def move(self, target: int, duration_s: float, t: float, max_speed_pulse_per_s: float | None = None) -> None:
        lo, hi = self.angle_limits
        self.position = self.position_at(t)
        self.target = float(min(max(target, lo), hi))
        if max_speed_pulse_per_s:  # as in the simulator: a short duration cannot beat the servo's top speed
            duration_s = max(duration_s, abs(self.target - self.position) / max_speed_pulse_per_s)
        self.t0, self.duration_s = t, duration_s
        self.torque = True  # a move powers the motor again

    def hold(self, t: float) -> None:
        """Stop where it is now (stop command, torque off)."""
        self.position = self.target = self.position_at(t)
        self.duration_s = 0.0


@dataclass(frozen=True)
class Trigger:
    """When a one-off fault fires: after the ``count``-th command of a ``kind`` ("move", "read", "frame":
    any command), or ``count`` seconds after the first frame arrived ("s"). Text form ``move:1``, ``s:2.5``."""

    kind: str
    count: float

    KINDS = ("move", "read", "frame", "s")

    @classmethod
    def parse(cls, text: str) -> Trigger:
        kind, _, n = str(text).partition(":")
        try:
            count = float(n)
        except ValueError:
            count = -1.0
        if kind not in cls.KINDS or count < 0 or (kind != "s" and count != int(count)):
            raise ValueError(f"expected move:N, read:N, frame:N or s:SECONDS (got {text!r})")
        return cls(kind, count)

    def fired(self, counts: dict[str, int], since_first_frame: float | None) -> bool:
        if self.kind == "s":
            return since_first_frame is not None and since_first_frame >= self.count
        return counts.get(self.kind, 0) >= self.count


@dataclass
class Faults:
    """Faults injected into the board's replies. Counters (``*_next``) apply to the next N replies; rates
    are probabilities per reply (seeded). ``silent_ids``: servos whose reads get no reply at all.
    ``reset_when``: the board resets once, going deaf and mute for ``reset_for_s`` (what it is sent
    meanwhile is lost; the servos carry on with their last move). ``vanish_when``: the port goes away for
    good (the pty is closed: the driver's next read or write fails)."""

    drop_next: int = 0
    corrupt_next: int = 0
    delay_s: float = 0.0
    drop_rate: float = 0.0
    corrupt_rate: float = 0.0
    garbage_rate: float = 0.0  # probability of a burst of random bytes before a reply
    silent_ids: set[int] = field(default_factory=set)
    reset_when: Trigger | None = None
    reset_for_s: float = 2.0
    vanish_when: Trigger | None = None


class BoardEmulator:
    """The virtual board. ``servo_ids``: the servos on its bus (default: the profile's arm and gripper), at
    ``positions`` (default 500, the gripper at its power-up 700). ``clock`` drives the servo ramps (tests
    pass a manual one); replies are timed on the wall clock. Reads of a servo that is not on the bus are
    answered with status -1, as the board does when a servo stays silent.

    For tests: :attr:`servos` (set voltages, temperatures, positions), :attr:`faults`, and what arrived in
    :attr:`commands`, :attr:`beeps`, :attr:`blinks`."""

    def __init__(self, servo_ids: Iterable[int] | None = None, *,
                 positions: dict[int, int] | None = None, clock: Callable[[], float] = time.monotonic,
                 battery_mv: int = 12_100, battery_period_s: float | None = 1.0, seed: int = 0,
                 profile: RobotProfile, log_path: str | Path | None = None) -> None:
        self.clock = clock
        self.max_speed_pulse_per_s = profile.max_speed_deg_per_s / profile.joints[0].deg_per_pulse
        positions = positions or {}
        default = {profile.gripper.servo_id: profile.gripper.full_closed_pulse}  # its power-up value
        self.servos: dict[int, VirtualServo] = {}
        for sid in profile.all_servo_ids if servo_ids is None else servo_ids:
            self.servos[sid] = VirtualServo(sid, position=float(positions.get(sid, default.get(sid, 500))))
        self.faults = Faults()
        self.battery_mv = battery_mv
        self.battery_period_s = battery_period_s
        self.beeps: list[Buzzer] = []
        self.blinks: list[Led] = []
        self.commands: deque[Command] = deque(maxlen=10_000)
        self.received = 0  # commands handled (moves, reads, ...), a cheap counter for benches
        self.bad_commands = 0  # frames with a valid checksum whose contents made no sense
        self.replies_sent = 0
        self.replies_dropped = 0
        self.replies_corrupted = 0
        self.decoder = FrameDecoder()
        self._rng = random.Random(seed)
        self._lock = threading.RLock()
        self._outbox: list[tuple[float, int, bytes]] = []  # (due, seq, bytes), a heap
        self._seq = 0
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._closed = False
        self._wake_r, self._wake_w = os.pipe()
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line editing: the bytes go through as they are
        os.set_blocking(self._master, False)
        self.port = os.ttyname(self._slave)
        self._next_battery = time.monotonic()
        self.counts: dict[str, int] = {"move": 0, "read": 0, "frame": 0}
        self.first_frame_at: float | None = None
        self.resets = 0
        self.resetting_until: float | None = None
        self.vanished = False
        self._log_file: TextIO | None = open(log_path, "a", buffering=1) if log_path is not None else None  # noqa: SIM115

    # --- lifecycle --------------------------------------------------------------------------------

    def start(self) -> BoardEmulator:
        if self._thread is None:
            self._thread = threading.Thread(target=self.serve_forever, name="board-emulator", daemon=True)
            self._thread.start()
        return self

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        try:
            os.write(self._wake_w, b"x")
        except OSError:
            pass
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        fds = [self._wake_r, self._wake_w] + ([] if self.vanished else [self._master, self._slave])
        for fd in fds:
            try:
                os.close(fd)
            except OSError:
                pass
        if self._log_file is not None:
            self._log_file.close()
            self._log_file = None

    def __enter__(self) -> BoardEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- state, for tests -------------------------------------------------------------------------

    def position(self, servo_id: int) -> float:
        with self._lock:
            return self.servos[servo_id].position_at(self.clock())

    def positions(self) -> dict[int, int]:
        with self._lock:
            t = self.clock()
            return {sid: int(round(s.position_at(t))) for sid, s in self.servos.items()}

    def log(self, event: str, **fields: Any) -> None:
        """One JSON line in the frame log (when there is one): wall time, monotonic time, the event."""
        if self._log_file is None:
            return
        record = {"t": round(time.time(), 6), "mono": round(time.monotonic(), 6), "event": event, **fields}
        try:
            self._log_file.write(json.dumps(record) + "\n")
        except ValueError:  # closed meanwhile
            pass

    # --- one-off faults ---------------------------------------------------------------------------

    def _check_triggers(self) -> None:
        f = self.faults
        since = None if self.first_frame_at is None else time.monotonic() - self.first_frame_at
        if f.vanish_when is not None and not self.vanished and f.vanish_when.fired(self.counts, since):
            self.vanish()
        if f.reset_when is not None and f.reset_when.fired(self.counts, since):
            f.reset_when = None  # once
            self.reset(f.reset_for_s)

    def reset(self, seconds: float) -> None:
        """The board resets: nothing is answered and whatever arrives is lost for ``seconds``."""
        with self._lock:
            self.resets += 1
            self.resetting_until = time.monotonic() + seconds
            self._outbox.clear()
            self.decoder.reset()
            self.log("reset", seconds=seconds, servos=self.positions())

    def end_reset(self) -> None:
        """A reset under way ends now (a test ends one when the driver has begun to wait, not at a set time)."""
        with self._lock:
            if self.resetting_until is not None:
                self.resetting_until = time.monotonic()

    def vanish(self) -> None:
        """The port goes away for good (an unplugged cable): the pty is closed."""
        with self._lock:
            if self.vanished:
                return
            self.vanished = True
            self._outbox.clear()
            for fd in (self._master, self._slave):
                try:
                    os.close(fd)
                except OSError:
                    pass
            self.log("vanish", servos=self.positions())

    # --- the loop ---------------------------------------------------------------------------------

    def serve_forever(self) -> None:
        try:
            self._loop()
        finally:
            self._drain()  # what was written before close() still counts (a stop sent on exit)

    def _drain(self) -> None:
        if self.vanished:
            return
        try:
            while select.select([self._master], [], [], 0.0)[0]:
                data = os.read(self._master, 65536)
                if not data:
                    break
                self._handle_bytes(data)
        except (OSError, ValueError):
            pass

    def _handle_bytes(self, data: bytes) -> None:
        if self.resetting_until is not None:
            if time.monotonic() < self.resetting_until:
                self.log("lost", frame=data.hex(), reason="resetting")
                return
            self._end_reset()
        self._handle_packets(self.decoder.feed(data))

    def _end_reset(self) -> None:
        self.resetting_until = None
        self.log("reset-done", servos=self.positions())
        if self.battery_period_s:
            self._next_battery = time.monotonic()

    def _handle_packets(self, packets: list[Packet]) -> None:
        for packet in packets:
            if self.resetting_until is not None or self.vanished:
                self.log("lost", frame=packet.encode().hex(), reason="resetting" if not self.vanished else "vanished")
                continue
            try:
                command = proto.decode_command(packet)
            except proto.ProtocolError as exc:
                self.bad_commands += 1
                log.debug("emulator: ignoring %s", exc)
                continue
            self.handle(command)

    def _loop(self) -> None:
        last_rx = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if any(w is not None and w.kind == "s" for w in (self.faults.reset_when, self.faults.vanish_when)):
                self._check_triggers()
            if self.vanished:
                select.select([self._wake_r], [], [], 0.05)
                continue
            if self.resetting_until is not None:
                if now >= self.resetting_until:
                    self._end_reset()
                else:
                    self._next_battery = max(self._next_battery, self.resetting_until)
            self._send_due(now)
            if self.battery_period_s and now >= self._next_battery:
                self._next_battery = now + self.battery_period_s
                self._write(proto.BatteryReport(self.battery_mv).encode())
            if self.decoder.pending and now - last_rx >= IDLE_FLUSH_S:
                # The line went quiet in the middle of a "frame": its header was noise. Look past it.
                self._handle_packets(self.decoder.flush())
            waits = [0.05]
            if self.resetting_until is not None:
                waits.append(self.resetting_until - now)
            if self.battery_period_s:
                waits.append(self._next_battery - now)
            if self._outbox:
                waits.append(self._outbox[0][0] - now)
            if self.decoder.pending:
                waits.append(last_rx + IDLE_FLUSH_S - now)
            try:
                ready, _, _ = select.select([self._master, self._wake_r], [], [], max(0.0, min(waits)))
            except (OSError, ValueError):
                if self.vanished:
                    continue
                return
            if self._master not in ready:
                continue
            try:
                with self._lock:
                    if self.vanished:
                        continue
                    data = os.read(self._master, 65536)
            except BlockingIOError:
                continue
            except OSError:  # EIO: nobody holds the slave open (cannot happen while we hold it)
                time.sleep(0.01)
                continue
            last_rx = time.monotonic()
            self._handle_bytes(data)

    def handle(self, command: Command) -> None:
        """Apply one command to the virtual board (queueing its reply, if it has one)."""
        with self._lock:
            self.received += 1
            self.commands.append(command)
            self.counts["frame"] += 1
            if self.first_frame_at is None:
                self.first_frame_at = time.monotonic()
            self._apply(command)
            if isinstance(command, proto.ServoMove):
                self.counts["move"] += 1
            elif isinstance(command, ServoRead):
                self.counts["read"] += 1
            if self._log_file is not None:
                self.log("rx", cmd=type(command).__name__, frame=command.encode().hex(), servos=self.positions())
            self._check_triggers()

    def _apply(self, command: Command) -> None:
        with self._lock:
            t = self.clock()
            if isinstance(command, proto.ServoMove):
                for sid, pos in command.positions:
                    if sid in self.servos:
                        self.servos[sid].move(pos, command.duration_ms / 1000.0, t, self.max_speed_pulse_per_s)
            elif isinstance(command, proto.ServoStop):
                for sid in command.servo_ids:
                    if sid in self.servos:
                        self.servos[sid].hold(t)
            elif isinstance(command, ServoRead):
                self._answer(command, t)
            elif isinstance(command, proto.ServoTorque):
                s = self.servos.get(command.servo_id)
                if s is not None:
                    if not command.on:
                        s.hold(t)
                    s.torque = command.on
            elif isinstance(command, proto.ServoWriteId):
                old = self._resolve(command.servo_id)
                if old is not None and command.new_id not in self.servos:
                    s = self.servos.pop(old)
                    s.servo_id = command.new_id
                    self.servos[command.new_id] = s
            elif isinstance(command, proto.ServoSetOffset):
                if command.servo_id in self.servos:
                    self.servos[command.servo_id].offset = max(-125, min(125, command.offset))
            elif isinstance(command, proto.ServoSaveOffset):
                if command.servo_id in self.servos:
                    s = self.servos[command.servo_id]
                    s.saved_offset = s.offset
            elif isinstance(command, proto.ServoSetAngleLimit):
                if command.servo_id in self.servos and command.low < command.high:
                    self.servos[command.servo_id].angle_limits = (command.low, command.high)
            elif isinstance(command, Buzzer):
                self.beeps.append(command)
            elif isinstance(command, Led):
                self.blinks.append(command)

    def _resolve(self, servo_id: int) -> int | None:
        if servo_id == BROADCAST_ID:
            return next(iter(self.servos)) if len(self.servos) == 1 else None
        return servo_id if servo_id in self.servos else None

    def _answer(self, read: ServoRead, t: float) -> None:
        if read.servo_id in self.faults.silent_ids:
            return
        sid = self._resolve(read.servo_id)
        if sid is None:
            zero: int | tuple[int, int] = (0, 0) if read.sub == Sub.READ_ANGLE_LIMIT else 0
            self._reply(proto.ServoReply(read.servo_id, read.sub, STATUS_NO_ANSWER, zero).encode())
            return
        s = self.servos[sid]
        value: int | tuple[int, int]
        if read.sub == Sub.READ_POSITION:
            value = int(round(s.position_at(t)))
        elif read.sub == Sub.READ_VOLTAGE:
            value = s.voltage_mv
        elif read.sub == Sub.READ_TEMPERATURE:
            value = s.temperature_c
        elif read.sub == Sub.READ_ID:
            value = sid
        elif read.sub == Sub.READ_OFFSET:
            value = s.offset
        else:
            value = s.angle_limits
        self._reply(proto.ServoReply(read.servo_id, read.sub, 0, value).encode())

    def _reply(self, frame: bytes) -> None:
        f, rng = self.faults, self._rng
        if f.drop_next > 0 or (f.drop_rate and rng.random() < f.drop_rate):
            f.drop_next = max(0, f.drop_next - 1)
            self.replies_dropped += 1
            self.log("drop", frame=frame.hex())
            return
        if f.corrupt_next > 0 or (f.corrupt_rate and rng.random() < f.corrupt_rate):
            f.corrupt_next = max(0, f.corrupt_next - 1)
            b = bytearray(frame)
            i = rng.randrange(2, len(b))  # leave the header, spoil the body or the checksum
            b[i] ^= 1 << rng.randrange(8)
            frame = bytes(b)
            self.replies_corrupted += 1
            self.log("corrupt", frame=frame.hex())
        if f.garbage_rate and rng.random() < f.garbage_rate:
            junk = bytes(rng.choice((0xAA, 0x55, rng.randrange(256))) for _ in range(rng.randrange(1, 12)))
            frame = junk + frame
            self.log("garbage", bytes=junk.hex())
        self._seq += 1
        heapq.heappush(self._outbox, (time.monotonic() + f.delay_s, self._seq, frame))
        if f.delay_s <= 0:
            self._send_due(time.monotonic())

    def _send_due(self, now: float) -> None:
        with self._lock:
            while self._outbox and self._outbox[0][0] <= now:
                _, _, frame = heapq.heappop(self._outbox)
                self.log("tx", frame=frame.hex())
                self._write(frame)
                self.replies_sent += 1

    def _write(self, data: bytes) -> None:
        if self.vanished or self.resetting_until is not None:
            return
        try:
            n = os.write(self._master, data)
        except (BlockingIOError, OSError):
            n = 0
        if n < len(data):  # nobody reads and the line is full: the rest is lost, as on a UART
            log.debug("emulator: %d reply bytes lost (nobody reading)", len(data) - n)


def _rate(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a probability 0..1, got {text!r}") from None
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a probability 0..1, got {text!r}")
    return v


def _seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not 0.0 <= v < 3600 or v != v:
        raise argparse.ArgumentTypeError(f"expected seconds 0..3600, got {text!r}")
    return v


def _trigger(text: str) -> Trigger:
    try:
        return Trigger.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m armsight.devices.emulator",
        description="A fake JetArm controller board on a pseudo-terminal; prints its port on the first line of "
                    "stdout, serves until Ctrl-C or SIGTERM. WHEN is move:N (after the N-th move frame), read:N, "
                    "frame:N (any command) or s:T (T seconds after the first frame).")
    parser.add_argument("--servos", default=None, help="servo ids on the bus (default: the profile's)")
    parser.add_argument("--profile", default=DEFAULT_PROFILE, help="robot profile (default %(default)s)")
    faults = parser.add_argument_group("faults (in the board's replies)")
    faults.add_argument("--drop", "--drop-rate", dest="drop", type=_rate, default=0.0, metavar="RATE",
                        help="probability of dropping a reply")
    faults.add_argument("--corrupt", "--corrupt-rate", dest="corrupt", type=_rate, default=0.0, metavar="RATE",
                        help="probability of flipping a bit of a reply")
    faults.add_argument("--garbage", "--garbage-rate", dest="garbage", type=_rate, default=0.0, metavar="RATE",
                        help="probability of random bytes before a reply")
    faults.add_argument("--delay", type=_seconds, default=0.0, metavar="S", help="seconds every reply is late")
    faults.add_argument("--reset", type=_trigger, default=None, metavar="WHEN",
                        help="the board resets once, at WHEN: silent, and deaf to what it is sent, for --reset-for")
    faults.add_argument("--reset-for", type=_seconds, default=2.0, metavar="S",
                        help="how long the reset lasts (default 2)")
    faults.add_argument("--vanish", type=_trigger, default=None, metavar="WHEN",
                        help="the port goes away for good at WHEN (the cable is pulled)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the fault dice (default 0)")
    parser.add_argument("--battery-period", type=_seconds, default=1.0, metavar="S",
                        help="seconds between battery reports (0: none; default 1)")
    parser.add_argument("--log", type=Path, default=None, metavar="FILE",
                        help="append every frame received, reply sent and fault as a JSON line (wall time t, "
                             "servo positions)")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        profile = get_profile(args.profile)
    except ConfigError as exc:
        parser.error(str(exc))
    try:
        ids = (list(profile.all_servo_ids) if args.servos is None
               else [int(s) for s in args.servos.split(",") if s.strip()])
    except ValueError:
        parser.error(f"--servos: expected comma-separated integers, got {args.servos!r}")
    emu = BoardEmulator(ids, profile=profile, battery_period_s=args.battery_period or None, seed=args.seed,
                        log_path=args.log)
    f = emu.faults
    f.drop_rate, f.corrupt_rate, f.garbage_rate, f.delay_s = args.drop, args.corrupt, args.garbage, args.delay
    f.reset_when, f.reset_for_s, f.vanish_when = args.reset, args.reset_for, args.vanish
    emu.log("start", port=emu.port, servos=emu.positions(), argv=list(sys.argv[1:] if argv is None else argv))

    def on_signal(signum: int, frame: Any) -> None:
        # Ends the loop between two frames (an exception here could cut one in half), then drains.
        emu._stop.set()
        try:
            os.write(emu._wake_w, b"x")
        except OSError:
            pass

    signal.signal(signal.SIGTERM, on_signal)
    if signal.getsignal(signal.SIGINT) != signal.SIG_IGN:
        signal.signal(signal.SIGINT, on_signal)
    print(emu.port, flush=True)
    print(f"board emulator on {emu.port} (servos {', '.join(map(str, ids))}); try:\n"
          f"  armsight robot doctor --robot board:{emu.port}\nCtrl-C to stop.", file=sys.stderr, flush=True)
    try:
        emu.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        emu.log("exit", servos=emu.positions())
        emu.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
