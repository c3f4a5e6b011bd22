"""The JetArm's controller board over USB serial: a :class:`~armsight.robot.servo_bus.ServoBus` that reads back.

:class:`BoardServoBus` speaks the board's protocol (:mod:`armsight.devices.protocol`) synchronously: a move
is one bus-servo move frame and returns at once; a read sends the request and waits for the matching reply
(same servo, same sub-command) with a timeout, retrying a few times; anything else the board sends meanwhile
(battery reports, late replies to earlier reads, line noise) is read and set aside. Positions always come
from the servos, never from the last command.

Like the vendor's driver it clamps a move's duration to 0.02..30 s and positions to 0..1000 - and logs a
warning when a clamp changes a value. Unlike it, it stops every servo when it closes (``with`` block, Ctrl-C
through its SIGINT handler, or interpreter exit through :mod:`atexit`).
"""

from __future__ import annotations

import atexit
import logging
import math
import os
import select
import signal
import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import serial

from armsight.devices import protocol as proto
from armsight.devices.protocol import BROADCAST_ID, FrameDecoder, ServoRead, ServoReply, Sub
from armsight.errors import ConfigError, DeviceError, Terminated

log = logging.getLogger(__name__)

BAUDRATE = 1_000_000
DEFAULT_PORT = "/dev/rrc"
USB_ID = "1a86:55d4"
# The vendor's clamps, applied before sending (jetarm.md).
DURATION_MIN_S = 0.02
DURATION_MAX_S = 30.0
# The board clamps every pulse it is sent to this range, whatever servo it drives.
BOARD_PULSE_MIN = 0
BOARD_PULSE_MAX = 1000
# Longest frame the board sends (SBUS reports, 36 bytes): a longer LEN is line noise, dropped at once.
MAX_REPLY_DATA = 64
_POLL_S = 0.005  # serial read granularity while waiting for a reply
BACKOFF = 1.5  # each retry after a silence waits this much longer than the try before
SILENCE_GRACE_S = 3.0  # a board that went quiet is waited for this long after the last byte (a reset: < 2 s)
MAX_HORIZON_S = 2.0  # a reply later than this is no reply
# A port that takes no byte of a frame for this long is stuck (the board stopped reading). Frames are a few
# dozen bytes and the USB link drains kilobytes a millisecond, so only a hung board or driver gets near it.
WRITE_STALL_S = 1.0
RIDE_OUT_TRY_S = 0.25  # each ask while a silent board is waited for

_READ_NAMES = {
    Sub.READ_POSITION: "position", Sub.READ_VOLTAGE: "voltage", Sub.READ_TEMPERATURE: "temperature",
    Sub.READ_ID: "id", Sub.READ_OFFSET: "offset", Sub.READ_ANGLE_LIMIT: "angle limit",
}


@dataclass
class BusStats:
    moves: int = 0
    reads: int = 0
    retries: int = 0
    timeouts: int = 0  # reads that got no answer at all, after every retry
    stale_replies: int = 0  # replies to requests of earlier reads (late answers), thrown away
    unsolicited: int = 0  # servo replies no request of ours accounts for
    silences_ridden: int = 0  # times the board went quiet (a reset) and came back within the grace
    resent_moves: int = 0  # moves sent again after a silence that may have swallowed them


@dataclass
class ReadTrace:
    """What one read saw, for the error message: it names the link's fault, not only the servo."""

    tries: int = 0
    silent: int = 0  # tries during which nothing at all came from the board
    unanswered: int = 0  # tries that got no reply although other bytes came (a dropped reply)
    crc: int = 0  # frames with a bad checksum
    garbage: int = 0  # bytes that fitted in no frame
    status: int = 0  # replies with status != 0: the board says the servo itself did not answer
    stale: int = 0  # late replies to earlier reads, thrown away
    started: float = 0.0
    ended: float = 0.0
    bytes_in: int = 0
    quiet_s: float = 0.0  # how long the board had sent nothing at all when the read gave up

    @property
    def took(self) -> float:
        return max(0.0, self.ended - self.started)

    def kind(self) -> str:
        """"servo" (the board says the servo is silent), "silent" (the board said nothing), "link"."""
        if self.status:
            return "servo"
        # Most of the read without a byte from the board (a report in transit at the start is no sign of life).
        if self.bytes_in == 0 or self.quiet_s >= 0.5 * self.took:
            return "silent"
        return "link"

    def describe(self) -> str:
        if self.status:
            return f"the board reports status {STATUS_NO_ANSWER_TEXT}: the servo did not answer it"
        if self.kind() == "silent":
            head = f"the board sent nothing at all for {self.quiet_s:.2f} s (no reply, no battery report)"
        else:
            head = f"no valid reply in {self.took:.2f} s"
        seen = [f"{n} {what}" for n, what in (
            (self.silent, "silent"), (self.unanswered, "dropped"), (self.crc, "bad CRC"),
            (self.garbage, "garbage bytes"), (self.stale, "stale")) if n]
        return f"{head}; seen: {', '.join(seen)}" if seen else head


STATUS_NO_ANSWER_TEXT = "-1"


class ServoNoAnswer(DeviceError):
    """A servo read that got no usable answer within its time budget; names the servo, the quantity and
    what the line showed. ``kind``: "servo" (the board reports the servo silent: its cable or power),
    "link" (replies dropped or garbled on the way: the USB link), "silent" (the board itself said
    nothing: unpowered, resetting, or hung)."""

    HINTS = {"servo": "is it connected and powered?",
             "link": "replies are lost or garbled on the USB link (cable, noise), not the servo's fault",
             "silent": "is the board powered (it resets in under 2 s)?"}

    def __init__(self, servo_id: int, quantity: str, reason: str, port: str, tries: int,
                 kind: str = "servo") -> None:
        self.servo_id, self.quantity, self.reason, self.tries, self.kind = servo_id, quantity, reason, tries, kind
        super().__init__(f"servo {servo_id} did not answer a {quantity} read on {port}: {reason} "
                         f"({tries} {'try' if tries == 1 else 'tries'}); {self.HINTS.get(kind, '')}".rstrip("; "))


@dataclass
class _Pending:
    """A read request on the wire whose reply has not been seen: replies are matched to the oldest
    pending request of the same servo and quantity (the board answers in order)."""

    key: tuple[int, int]
    sent: float
    call: int


def parse_board_spec(spec: str) -> str:
    """``board:/dev/rrc`` -> ``/dev/rrc`` (a bare port is accepted too)."""
    port = spec[len("board:"):] if spec.startswith("board:") else spec
    if not port:
        raise ConfigError("give the board's serial port, e.g. board:/dev/rrc", key="--robot", value=spec)
    return port


class BoardServoBus:
    """The servo bus of the real arm. ``port``: a device path (``/dev/rrc``, ``/dev/ttyACM0``, a pty) or any
    pyserial URL. ``servo_ids``: the servos :meth:`stop` stops (the arm's and the gripper's).

    Reads: the first try waits ``read_timeout_s`` (longer once replies have been seen to come late), each
    retry waits :data:`BACKOFF` times longer, and a read gives up after ``retries`` retries or
    ``read_budget_s`` seconds, whichever comes first; a reply with a bad checksum is asked again at once.
    Replies are matched to requests (the board answers in order): a late reply to an earlier read is
    thrown away, never taken for the answer to this one. When the board falls silent altogether (no reply,
    no battery report) a read waits up to ``silence_grace_s`` from the last byte heard for it to come back
    (a board reset takes under 2 s), reopening the port once, and sends the last move again if no answer
    since it went out showed the board had it. A port that fails (unplugged, gone) is a :class:`DeviceError` at once.

    ``handle_signals`` installs SIGINT and SIGTERM handlers (main thread only, and not for a signal that is
    ignored) that write a stop frame at once and then do what the previous handler did (by default: raise
    KeyboardInterrupt, or :class:`~armsight.errors.Terminated` for SIGTERM); they are restored on close.
    """

    def __init__(self, port: str = DEFAULT_PORT, *, baudrate: int = BAUDRATE,
                 servo_ids: Sequence[int], read_timeout_s: float = 0.1, retries: int = 6,
                 read_budget_s: float | None = None, silence_grace_s: float = SILENCE_GRACE_S,
                 stop_on_close: bool = True, handle_signals: bool = True, handle_sigint: bool | None = None) -> None:
        self.port = port
        self.baudrate = baudrate
        self.servo_ids = tuple(servo_ids)
        self.read_timeout_s = float(read_timeout_s)
        self.retries = int(retries)
        self.read_budget_s = float(read_budget_s) if read_budget_s is not None else max(1.0, 4 * self.read_timeout_s)
        self.silence_grace_s = float(silence_grace_s)
        self.stop_on_close = stop_on_close
        self.stats = BusStats()
        self.battery_mv: int | None = None  # the board's last unasked battery report
        self.decoder = FrameDecoder(max_len=MAX_REPLY_DATA)
        self.stop_sent_at: float | None = None  # time.time() of the last stop frame written
        self._lock = threading.RLock()
        self._closed = False
        self._ser = _open_serial(port, baudrate)
        self._pending: deque[_Pending] = deque()
        # Seconds from a request to its reply: as long as they can have been (a reply to the oldest request
        # it may answer), for how long a reply may still come; and only those that cannot be mistaken (one
        # request out), for how long a first try waits.
        self._latencies: deque[float] = deque(maxlen=16)
        self._clear_latencies: deque[float] = deque(maxlen=16)
        self._call = 0
        self._last_rx = time.monotonic()  # the board counts as heard when the port opens
        self._last_move: tuple[float, bytes] | None = None  # (time sent, frame)
        # When the latest request we got an answer to was sent: the board handles frames in order, so a
        # move sent before it certainly arrived.
        self._confirmed_until = 0.0
        self._prev_handlers: dict[int, Any] = {}
        if handle_sigint is not None:  # the older name of the flag
            handle_signals = handle_sigint
        if handle_signals and threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                prev = signal.getsignal(signum)
                if prev != signal.SIG_IGN:  # a process told to ignore a signal keeps ignoring it
                    self._prev_handlers[signum] = prev
                    signal.signal(signum, self._on_signal)
        atexit.register(self.close)

    # --- the ServoBus interface -------------------------------------------------------------------

    def move(self, duration_s: float, targets: Sequence[tuple[int, int]]) -> None:
        """One move frame: every servo ramps from where it is to its pulse over ``duration_s``."""
        if not targets:
            return
        duration = _finite(duration_s, "move duration (s)")
        clamped = min(max(duration, DURATION_MIN_S), DURATION_MAX_S)
        if clamped != duration:
            log.warning("move duration %.3f s clamped to %.2f s (the board takes %.2f..%.0f s)", duration,
                        clamped, DURATION_MIN_S, DURATION_MAX_S)
        positions = []
        for sid, pulse in targets:
            p = _finite(pulse, f"pulse of servo {sid}")
            q = int(round(min(max(p, BOARD_PULSE_MIN), BOARD_PULSE_MAX)))
            if q != int(round(p)):
                log.warning("servo %d: pulse %g clamped to %d (the board takes %d..%d)", sid, p, q, BOARD_PULSE_MIN,
                            BOARD_PULSE_MAX)
            positions.append((int(sid), q))
        frame = proto.ServoMove(int(round(clamped * 1000)), tuple(positions)).encode()
        with self._lock:
            self._send(frame)
            self._last_move = (time.monotonic(), frame)
            self.stats.moves += 1
            self._pump()  # a port that has gone away shows at once, not at the next read

    def read_positions(self, servo_ids: Sequence[int]) -> dict[int, int]:
        return {sid: self.read_position(sid) for sid in servo_ids}

    def stop(self) -> None:
        """Stop every servo of ``servo_ids`` where it is."""
        self._send(proto.ServoStop(self.servo_ids).encode())
        self.stop_sent_at = time.time()
        self._last_move = None

    # --- more of the board ------------------------------------------------------------------------

    def read_position(self, servo_id: int) -> int:
        return int(self._read(Sub.READ_POSITION, servo_id))

    def read_voltage(self, servo_id: int) -> float:
        """The servo's supply voltage in volts."""
        return int(self._read(Sub.READ_VOLTAGE, servo_id)) / 1000.0

    def read_temperature(self, servo_id: int) -> int:
        """Degrees Celsius."""
        return int(self._read(Sub.READ_TEMPERATURE, servo_id))

    def read_offset(self, servo_id: int) -> int:
        return int(self._read(Sub.READ_OFFSET, servo_id))

    def read_angle_limits(self, servo_id: int) -> tuple[int, int]:
        low, high = self._read(Sub.READ_ANGLE_LIMIT, servo_id)
        return int(low), int(high)

    def read_id(self, servo_id: int = BROADCAST_ID) -> int:
        """The id of ``servo_id``, or with the default (254) of the only servo on the bus."""
        return int(self._read(Sub.READ_ID, servo_id))

    def set_torque(self, servo_id: int, on: bool) -> None:
        self._send(proto.ServoTorque(servo_id, on).encode())

    def write_id(self, servo_id: int, new_id: int) -> None:
        self._send(proto.ServoWriteId(servo_id, new_id).encode())

    def set_offset(self, servo_id: int, offset: int) -> None:
        self._send(proto.ServoSetOffset(servo_id, offset).encode())

    def save_offset(self, servo_id: int) -> None:
        self._send(proto.ServoSaveOffset(servo_id).encode())

    def set_angle_limits(self, servo_id: int, low: int, high: int) -> None:
        self._send(proto.ServoSetAngleLimit(servo_id, low, high).encode())

    def beep(self, freq_hz: int = 1900, on_s: float = 0.05, off_s: float = 0.01, repeat: int = 1) -> None:
        self._send(proto.Buzzer(int(freq_hz), int(round(on_s * 1000)), int(round(off_s * 1000)), int(repeat)).encode())

    def blink(self, on_s: float = 0.1, off_s: float = 0.1, repeat: int = 1, led_id: int = 1) -> None:
        self._send(proto.Led(int(led_id), int(round(on_s * 1000)), int(round(off_s * 1000)), int(repeat)).encode())

    def wait(self, seconds: float) -> None:
        """Wait while listening to the port: a board that goes away ends the wait at once with a
        :class:`DeviceError` (a plain sleep would notice only at the next read)."""
        end = time.monotonic() + max(0.0, seconds)
        with self._lock:
            while True:
                self._pump(wait_s=min(0.02, max(0.0, end - time.monotonic())))
                if time.monotonic() >= end:
                    return

    # --- lifecycle --------------------------------------------------------------------------------

    def close(self) -> None:
        """Stop the servos (unless ``stop_on_close`` is off), restore the signal handlers, close the port."""
        with self._lock:
            if self._closed:
                return
            try:
                if self.stop_on_close:
                    self.stop()
                    self._ser.flush()
            except (DeviceError, serial.SerialException, OSError) as exc:
                log.warning("could not stop the servos on %s: %s", self.port, exc)
            finally:
                self._closed = True
                self._restore_signals()
                atexit.unregister(self.close)
                try:
                    self._ser.close()
                except (serial.SerialException, OSError):
                    pass

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> BoardServoBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _on_signal(self, signum: int, frame: Any) -> None:
        if not self._closed:
            what = "interrupted" if signum == signal.SIGINT else "terminated"
            try:
                # Straight to the port, without the lock: the interrupted code may hold it.
                _write_all(self._ser, proto.ServoStop(self.servo_ids).encode())
                self._ser.flush()
                self.stop_sent_at = time.time()
                log.warning("%s: stopping the servos", what)
            except (serial.SerialException, OSError) as exc:
                log.warning("%s: could not stop the servos on %s: %s", what, self.port, exc)
        prev = self._prev_handlers.get(signum)
        if callable(prev):
            prev(signum, frame)
        elif signum == signal.SIGTERM:
            raise Terminated(signum)
        else:  # SIG_DFL (or unknown, set from C): end the program as Ctrl-C does
            raise KeyboardInterrupt

    # The older name, kept for callers that compare handlers.
    _on_sigint = _on_signal

    def _restore_signals(self) -> None:
        handlers, self._prev_handlers = self._prev_handlers, {}
        for signum, prev in handlers.items():
            try:
                if signal.getsignal(signum) == self._on_signal:
                    signal.signal(signum, prev)
            except (ValueError, TypeError):  # not in the main thread: leave it (it stops nothing once closed)
                pass

    # --- the wire ---------------------------------------------------------------------------------

    def _send(self, frame: bytes) -> None:
        with self._lock:
            if self._closed:
                raise DeviceError(f"the controller board on {self.port} is closed")
            try:
                _write_all(self._ser, frame)
            except (serial.SerialException, OSError) as exc:
                raise DeviceError(f"controller board on {self.port}: write failed ({_why(exc)}); "
                                  "unplugged?") from None

    def _horizon(self) -> float:
        """How long a request's reply may still come: beyond the read timeout when replies have come late."""
        late = max(self._latencies, default=0.0)
        return min(MAX_HORIZON_S, max(self.read_timeout_s, 1.5 * late + 0.02))

    def _first_wait(self) -> float:
        late = max(self._clear_latencies, default=0.0)
        return min(self.read_budget_s, max(self.read_timeout_s, 1.25 * late + 0.01))

    def _expire(self, now: float) -> None:
        horizon = self._horizon()
        while self._pending and self._pending[0].sent + horizon < now:
            self._pending.popleft()
        if any(p.sent + horizon < now for p in self._pending):
            self._pending = deque(p for p in self._pending if p.sent + horizon >= now)

    def _read(self, sub: Sub, servo_id: int) -> int | tuple[int, int]:
        request = ServoRead(sub, servo_id)
        key = (int(sub), int(servo_id))
        what = _READ_NAMES[sub]
        frame = request.encode()
        with self._lock:
            self.stats.reads += 1
            self._call += 1
            call = self._call
            trace = ReadTrace(started=time.monotonic())
            bytes0, crc0, junk0, stale0 = (self.decoder.stats.bytes_in, self.decoder.stats.crc_errors,
                                           self.decoder.stats.bytes_discarded, self.stats.stale_replies)

            def seen() -> None:
                trace.ended = time.monotonic()
                trace.quiet_s = trace.ended - self._last_rx
                trace.bytes_in = self.decoder.stats.bytes_in - bytes0
                trace.crc = self.decoder.stats.crc_errors - crc0
                trace.garbage = self.decoder.stats.bytes_discarded - junk0
                trace.stale = self.stats.stale_replies - stale0

            # What arrived before we ask (late replies, reports) is set aside; a reply to an earlier read
            # that may still be on its way is waited for, so that it cannot pass for this one's.
            self._pump()
            while any(p.key == key for p in self._pending):
                self._expire(time.monotonic())
                if not any(p.key == key for p in self._pending):
                    break
                self._pump(wait_s=0.005)
            # The budget is the time the tries have waited for the board, each at most its own window: a thread
            # the machine did not run for a while (a loaded machine) has not given the board more chances.
            spent = 0.0
            wait = self._first_wait()
            reply = None
            while True:
                if trace.tries:
                    self.stats.retries += 1
                    seen()
                    log.info("servo %d: %s read, try %d (%s)", servo_id, what, trace.tries + 1, trace.describe())
                trace.tries += 1
                self._send(frame)
                sent = time.monotonic()
                self._pending.append(_Pending(key, sent, call))
                bytes_before = self.decoder.stats.bytes_in
                window = min(wait, max(self.read_budget_s - spent, 0.001))
                reply, why = self._await(key, call, sent + window)
                spent += min(time.monotonic() - sent, window)
                if reply is not None and reply.ok:
                    return reply.value
                if reply is not None:
                    trace.status += 1
                elif why == "silence":
                    if self.decoder.stats.bytes_in == bytes_before:
                        trace.silent += 1
                    else:
                        trace.unanswered += 1
                if trace.tries > self.retries or spent >= self.read_budget_s or trace.status >= 2:
                    break
                if why == "silence":
                    wait *= BACKOFF
            seen()
            if trace.kind() == "silent" and self.silence_grace_s > 0:
                value = self._ride_out_silence(frame, key, call, trace)
                if value is not None:
                    return value
                seen()
            if trace.kind() != "servo":
                self.stats.timeouts += 1
            raise ServoNoAnswer(servo_id, what, trace.describe(), self.port, trace.tries, trace.kind())

    def _ride_out_silence(self, frame: bytes, key: tuple[int, int], call: int,
                          trace: ReadTrace) -> int | tuple[int, int] | None:
        """The board said nothing at all: it may be resetting. Reopen the port, ask again now and then
        until ``silence_grace_s`` after the last byte heard; when it answers, send the last move again if
        it went out during the silence. None: still silent, or the board answered that the servo did not
        (counted in ``trace``)."""
        quiet_since = self._last_rx
        give_up = quiet_since + self.silence_grace_s
        unconfirmed = self._last_move is not None and self._last_move[0] > self._confirmed_until
        log.warning("the controller board on %s has been silent for %.1f s (a reset?); waiting up to %.1f s "
                    "for it", self.port, time.monotonic() - quiet_since, self.silence_grace_s)
        self._reopen()
        first = True  # asked at least once after the reopen, however late the machine ran this thread
        while first or time.monotonic() < give_up:
            trace.tries += 1
            self._send(frame)
            sent = time.monotonic()
            self._pending.append(_Pending(key, sent, call))
            reply, _ = self._await(key, call, sent + RIDE_OUT_TRY_S if first else min(give_up, sent + RIDE_OUT_TRY_S))
            first = False
            if reply is not None and reply.ok:
                self.stats.silences_ridden += 1
                log.warning("the controller board on %s answers again after %.1f s of silence", self.port,
                            time.monotonic() - quiet_since)
                if unconfirmed and self._last_move is not None:
                    # No answer since that move went out: the reset may have swallowed it, and it is wanted
                    # still (a move is absolute: sending it twice is harmless).
                    self._send(self._last_move[1])
                    self._last_move = (time.monotonic(), self._last_move[1])
                    self.stats.resent_moves += 1
                    log.warning("sent the last move again (it went out while the board was silent)")
                return reply.value
            if reply is not None:
                trace.status += 1  # the board is back and says the servo did not answer: the error names the servo
                return None
        return None

    def _reopen(self) -> None:
        try:
            self._ser.close()
        except (serial.SerialException, OSError):
            pass
        self._ser = _open_serial(self.port, self.baudrate)
        self.decoder.reset()
        self._pending.clear()

    def _pump(self, wait_s: float = 0.0) -> None:
        """Read what the port has (waiting up to ``wait_s`` for the first byte) and account for it."""
        self._await(None, -1, time.monotonic() + wait_s, flush=False)

    def _await(self, key: tuple[int, int] | None, call: int, deadline: float,
               flush: bool = True) -> tuple[ServoReply | None, str]:
        """Read until the reply to a request of read ``call`` for ``key`` arrives or ``deadline`` passes;
        account for every other reply. Returns (reply, why): why is "reply", "crc" (a frame with a bad
        checksum came and nothing else is pending: it was most likely ours, ask again now) or "silence".
        At the deadline a header still waiting for its frame is given up (it was line noise) and what
        followed it is looked at too."""
        crc0 = self.decoder.stats.crc_errors
        while True:
            now = time.monotonic()
            try:
                waiting = self._ser.in_waiting
                data = self._ser.read(max(1, waiting)) if waiting or now < deadline else b""
            except (serial.SerialException, OSError) as exc:
                raise DeviceError(f"controller board on {self.port}: read failed ({_why(exc)}); "
                                  "unplugged?") from None
            timed_out = not data and time.monotonic() >= deadline
            if data:
                self._last_rx = time.monotonic()
                packets = self.decoder.feed(data)
            elif timed_out and flush:
                packets = self.decoder.flush()
            else:
                packets = []
            found: ServoReply | None = None
            for packet in packets:
                try:
                    reply = proto.decode_reply(packet)
                except proto.ProtocolError as exc:
                    log.debug("board: ignoring %s", exc)
                    continue
                if isinstance(reply, proto.BatteryReport):
                    self.battery_mv = reply.millivolts
                    continue
                owner = self._match(reply)
                if owner is None:
                    self.stats.unsolicited += 1
                    log.debug("board: set aside unrequested %s", reply)
                elif found is None and key is not None and owner.key == key and owner.call == call:
                    found = reply
                else:
                    self.stats.stale_replies += 1
                    log.debug("board: threw away %s (a late answer to an earlier read)", reply)
            if found is not None:
                return found, "reply"
            if key is not None and self.decoder.stats.crc_errors > crc0 and not self.decoder.pending:
                return None, "crc"
            if timed_out:
                return None, "silence"

    def _match(self, reply: ServoReply) -> _Pending | None:
        """The oldest pending request this reply answers (removed from the queue), learning the latency."""
        now = time.monotonic()
        def answers(p: _Pending) -> bool:
            return p.key[0] == int(reply.sub) and (p.key[1] == reply.servo_id or p.key[1] == BROADCAST_ID)

        for i, p in enumerate(self._pending):
            if answers(p):
                del self._pending[i]
                self._confirmed_until = max(self._confirmed_until, p.sent)
                self._latencies.append(now - p.sent)
                if not any(answers(q) for q in self._pending):
                    self._clear_latencies.append(now - p.sent)
                return p
        return None


def _write_all(ser: serial.SerialBase, frame: bytes) -> None:
    """Write all of ``frame``, failing only when the port takes no byte for :data:`WRITE_STALL_S`.

    pyserial's own write judges its timeout on the wall clock after ``os.write`` returned: a process that was
    not scheduled for a second (a loaded machine) got "Write timeout" for a frame that had gone out whole. A
    stall is judged by ``select`` instead, which says whether the port could take bytes, however late this
    thread runs. A pyserial URL (``socket://``, ``loop://``) has no descriptor and keeps its own write."""
    fd = getattr(ser, "fd", None)
    if not isinstance(fd, int) or not ser.is_open:
        ser.write(frame)
        return
    view = memoryview(frame)
    while view:
        try:
            view = view[os.write(fd, view):]  # the descriptor is non-blocking (pyserial opens it so)
        except BlockingIOError:
            pass
        except InterruptedError:
            continue
        if view and not select.select([], [fd], [], WRITE_STALL_S)[1]:
            raise serial.SerialTimeoutException(f"the port took no byte for {WRITE_STALL_S:g} s")


def _why(exc: BaseException) -> str:
    text = str(exc)
    if "returned no data" in text or "Errno 5" in text:
        return "the device is gone"
    return text


def _finite(x: Any, what: str) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ConfigError(f"{what} must be a number", value=x) from None
    if not math.isfinite(v):
        raise ConfigError(f"{what} must be finite", value=x)
    return v


def _open_serial(port: str, baudrate: int) -> serial.SerialBase:
    is_url = "://" in port
    if not is_url and not os.path.exists(port):
        hint = f" (the JetArm's board is USB id {USB_ID}, usually /dev/rrc or /dev/ttyACM0)"
        raise DeviceError(f"controller board not found: no serial port {port}; is it plugged in?{hint}")
    try:
        return serial.serial_for_url(port, baudrate=baudrate, timeout=_POLL_S, write_timeout=1.0)
    except serial.SerialException as exc:
        reason = str(exc)
        if isinstance(exc.__context__, PermissionError) or "Permission denied" in reason:
            raise DeviceError(f"controller board on {port}: permission denied (add yourself to the dialout "
                              f"group, or check the udev rule for {USB_ID})") from None
        raise DeviceError(f"controller board on {port} could not be opened: {reason}") from None


def open_board(spec: str, **kwargs: Any) -> BoardServoBus:
    """``board:PORT`` (or a bare port) -> an open :class:`BoardServoBus`."""
    return BoardServoBus(parse_board_spec(spec), **kwargs)
