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
import signal
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import serial

from armsight.devices import protocol as proto
from armsight.devices.protocol import BROADCAST_ID, FrameDecoder, ServoRead, ServoReply, Sub
from armsight.errors import ConfigError, DeviceError
from armsight.robot.profile import JETARM, PULSE_MAX, PULSE_MIN

log = logging.getLogger(__name__)

BAUDRATE = 1_000_000
DEFAULT_PORT = "/dev/rrc"
USB_ID = "1a86:55d4"
# The vendor's clamps, applied before sending (jetarm.md).
DURATION_MIN_S = 0.02
DURATION_MAX_S = 30.0
# Longest frame the board sends (SBUS reports, 36 bytes): a longer LEN is line noise, dropped at once.
MAX_REPLY_DATA = 64
_POLL_S = 0.005  # serial read granularity while waiting for a reply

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
    stale_replies: int = 0  # replies nobody was waiting for (late answers to earlier reads)


class ServoNoAnswer(DeviceError):
    """A servo read that got no usable answer after every try; names the servo, the quantity and why."""

    def __init__(self, servo_id: int, quantity: str, reason: str, port: str, tries: int) -> None:
        self.servo_id, self.quantity, self.reason, self.tries = servo_id, quantity, reason, tries
        super().__init__(f"servo {servo_id} did not answer a {quantity} read on {port}: {reason} "
                         f"({tries} {'try' if tries == 1 else 'tries'}); is it connected and powered?")


def parse_board_spec(spec: str) -> str:
    """``board:/dev/rrc`` -> ``/dev/rrc`` (a bare port is accepted too)."""
    port = spec[len("board:"):] if spec.startswith("board:") else spec
    if not port:
        raise ConfigError("give the board's serial port, e.g. board:/dev/rrc", key="--robot", value=spec)
    return port


class BoardServoBus:
    """The servo bus of the real arm. ``port``: a device path (``/dev/rrc``, ``/dev/ttyACM0``, a pty) or any
    pyserial URL. ``servo_ids``: the servos :meth:`stop` stops (the arm's and the gripper's).

    ``read_timeout_s`` bounds one attempt of a read, ``retries`` the further attempts. ``handle_sigint``
    installs a SIGINT handler (main thread only, and not when SIGINT is ignored) that stops the servos and
    then does what the previous handler did (by default: raise KeyboardInterrupt); the previous handler is
    restored on close.
    """

    def __init__(self, port: str = DEFAULT_PORT, *, baudrate: int = BAUDRATE,
                 servo_ids: Sequence[int] = JETARM.all_servo_ids, read_timeout_s: float = 0.1, retries: int = 2,
                 stop_on_close: bool = True, handle_sigint: bool = True) -> None:
        self.port = port
        self.servo_ids = tuple(servo_ids)
        self.read_timeout_s = float(read_timeout_s)
        self.retries = int(retries)
        self.stop_on_close = stop_on_close
        self.stats = BusStats()
        self.battery_mv: int | None = None  # the board's last unasked battery report
        self.decoder = FrameDecoder(max_len=MAX_REPLY_DATA)
        self._lock = threading.RLock()
        self._closed = False
        self._ser = _open_serial(port, baudrate)
        self._prev_sigint: Any = None
        self._sigint_installed = False
        if handle_sigint and threading.current_thread() is threading.main_thread():
            self._prev_sigint = signal.getsignal(signal.SIGINT)
            if self._prev_sigint != signal.SIG_IGN:  # a process told to ignore Ctrl-C keeps ignoring it
                signal.signal(signal.SIGINT, self._on_sigint)
                self._sigint_installed = True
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
            q = int(round(min(max(p, PULSE_MIN), PULSE_MAX)))
            if q != int(round(p)):
                log.warning("servo %d: pulse %g clamped to %d (the board takes %d..%d)", sid, p, q, PULSE_MIN,
                            PULSE_MAX)
            positions.append((int(sid), q))
        self._send(proto.ServoMove(int(round(clamped * 1000)), tuple(positions)).encode())
        self.stats.moves += 1

    def read_positions(self, servo_ids: Sequence[int]) -> dict[int, int]:
        return {sid: self.read_position(sid) for sid in servo_ids}

    def stop(self) -> None:
        """Stop every servo of ``servo_ids`` where it is."""
        self._send(proto.ServoStop(self.servo_ids).encode())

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

    # --- lifecycle --------------------------------------------------------------------------------

    def close(self) -> None:
        """Stop the servos (unless ``stop_on_close`` is off), restore the SIGINT handler, close the port."""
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
                self._restore_sigint()
                atexit.unregister(self.close)
                self._ser.close()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> BoardServoBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _on_sigint(self, signum: int, frame: Any) -> None:
        if not self._closed:
            log.warning("interrupted: stopping the servos")
            try:
                # Straight to the port, without the lock: the interrupted code may hold it.
                self._ser.write(proto.ServoStop(self.servo_ids).encode())
                self._ser.flush()
            except (serial.SerialException, OSError) as exc:
                log.warning("could not stop the servos on %s: %s", self.port, exc)
        if callable(self._prev_sigint):
            self._prev_sigint(signum, frame)
        else:  # SIG_DFL (or unknown, set from C): end the program as Ctrl-C does
            raise KeyboardInterrupt

    def _restore_sigint(self) -> None:
        if not self._sigint_installed:
            return
        self._sigint_installed = False
        try:
            if signal.getsignal(signal.SIGINT) == self._on_sigint:
                signal.signal(signal.SIGINT, self._prev_sigint)
        except ValueError:  # not in the main thread: leave it (it stops nothing once we are closed)
            pass

    # --- the wire ---------------------------------------------------------------------------------

    def _send(self, frame: bytes) -> None:
        with self._lock:
            if self._closed:
                raise DeviceError(f"the controller board on {self.port} is closed")
            try:
                self._ser.write(frame)
            except (serial.SerialException, OSError) as exc:
                raise DeviceError(f"controller board on {self.port}: write failed ({exc}); unplugged?") from None

    def _read(self, sub: Sub, servo_id: int) -> int | tuple[int, int]:
        request = ServoRead(sub, servo_id)
        what = _READ_NAMES[sub]
        tries = self.retries + 1
        with self._lock:
            self.stats.reads += 1
            # Set aside what arrived before we ask (late replies, reports).
            self._receive(lambda r: False, time.monotonic(), give_up_at_deadline=False)
            failure = None
            for attempt in range(tries):
                if attempt:
                    self.stats.retries += 1
                    log.info("servo %d: %s read, try %d of %d (%s)", servo_id, what, attempt + 1, tries, failure)
                self._send(request.encode())
                reply = self._receive(lambda r: _answers(r, request), time.monotonic() + self.read_timeout_s)
                if reply is None:
                    failure = f"no answer within {self.read_timeout_s * 1000:.0f} ms"
                    continue
                if not reply.ok:
                    failure = f"the board reports status {reply.status}: the servo did not answer it"
                    continue
                return reply.value
        if failure and failure.startswith("no answer"):
            self.stats.timeouts += 1
        raise ServoNoAnswer(servo_id, what, failure or "no answer", self.port, tries)

    def _receive(self, want: Callable[[ServoReply], bool], deadline: float,
                 give_up_at_deadline: bool = True) -> ServoReply | None:
        """Read until a reply ``want`` accepts arrives or ``deadline`` passes; set the rest aside. At the
        deadline a header still waiting for its frame is given up (it was line noise) and what followed it
        is looked at too."""
        found: ServoReply | None = None
        while True:
            now = time.monotonic()
            try:
                waiting = self._ser.in_waiting
                data = self._ser.read(max(1, waiting)) if waiting or now < deadline else b""
            except (serial.SerialException, OSError) as exc:
                raise DeviceError(f"controller board on {self.port}: read failed ({exc}); unplugged?") from None
            timed_out = not data and now >= deadline
            if data:
                packets = self.decoder.feed(data)
            elif timed_out and give_up_at_deadline:
                packets = self.decoder.flush()
            else:
                packets = []
            for packet in packets:
                try:
                    reply = proto.decode_reply(packet)
                except proto.ProtocolError as exc:
                    log.debug("board: ignoring %s", exc)
                    continue
                if isinstance(reply, proto.BatteryReport):
                    self.battery_mv = reply.millivolts
                elif found is None and want(reply):
                    found = reply
                else:
                    self.stats.stale_replies += 1
                    log.debug("board: set aside %s", reply)
            if found is not None or timed_out:
                return found


def _answers(reply: ServoReply, request: ServoRead) -> bool:
    return reply.sub == request.sub and (reply.servo_id == request.servo_id or request.servo_id == BROADCAST_ID)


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
