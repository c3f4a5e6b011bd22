"""The controller board's serial protocol (``shared/jetarm.md``): frames, a streaming decoder, commands.

A frame on the wire is ``AA 55 FUNC LEN DATA... CRC``: LEN counts the DATA bytes, CRC is CRC-8/MAXIM over
FUNC, LEN and DATA. :func:`encode_frame` builds one; :class:`FrameDecoder` takes bytes as they arrive and
hands back :class:`Packet` s (a frame's function and data), resynchronising after garbage and counting bad
checksums instead of raising.

The commands the host sends are small frozen dataclasses with wire units (milliseconds, pulses, millivolts)
so that no unit is ever guessed: ``cmd.encode()`` gives the frame's bytes and :func:`decode_command` turns a
packet back into the command. What the board sends back is decoded by :func:`decode_reply`. Bus-servo
requests start with the sub-command; the board's replies start with the servo id, then the sub-command, a
status byte (0 = ok) and the value.
"""

from __future__ import annotations

import struct
from collections import deque
from dataclasses import dataclass
from enum import IntEnum
from typing import ClassVar

from armsight.errors import DeviceError

HEADER = b"\xaa\x55"
MAX_DATA = 255  # LEN is one byte
BROADCAST_ID = 254  # "whichever servo is on the bus" (reading the id of a lone servo)


class ProtocolError(DeviceError):
    """A frame whose contents do not follow the protocol (unknown sub-command, wrong length, out of range)."""


class Func(IntEnum):
    SYS = 0
    LED = 1
    BUZZER = 2
    MOTOR = 3
    PWM_SERVO = 4
    BUS_SERVO = 5
    KEY = 6
    IMU = 7
    GAMEPAD = 8
    SBUS = 9
    OLED = 10


MAX_FUNC = max(Func)


class Sub(IntEnum):
    """Bus-servo sub-commands (the first DATA byte of a function-5 request)."""

    MOVE = 0x01
    STOP = 0x03
    READ_POSITION = 0x05
    READ_VOLTAGE = 0x07
    READ_TEMPERATURE = 0x09
    TORQUE_OFF = 0x0B
    TORQUE_ON = 0x0C
    WRITE_ID = 0x10
    READ_ID = 0x12
    SET_OFFSET = 0x20
    READ_OFFSET = 0x22
    SAVE_OFFSET = 0x24
    SET_ANGLE_LIMIT = 0x30
    READ_ANGLE_LIMIT = 0x32


# What each read answers with (after id, sub-command, status): struct format of the value.
READ_VALUE_FORMAT: dict[Sub, str] = {
    Sub.READ_POSITION: "<h",  # pulses (a servo may report a little outside 0..1000)
    Sub.READ_VOLTAGE: "<H",  # millivolts
    Sub.READ_TEMPERATURE: "<B",  # degrees Celsius
    Sub.READ_ID: "<B",
    Sub.READ_OFFSET: "<b",  # pulses
    Sub.READ_ANGLE_LIMIT: "<HH",  # low, high pulses
}
READ_SUBS = frozenset(READ_VALUE_FORMAT)

# SYS reports from the board: sub-command 0x04 carries the battery voltage in millivolts.
SYS_BATTERY = 0x04


# --- CRC and frames ---------------------------------------------------------------------------------

def _crc8_maxim_table() -> bytes:
    table = bytearray(256)
    for i in range(256):
        c = i
        for _ in range(8):
            c = (c >> 1) ^ 0x8C if c & 1 else c >> 1
        table[i] = c
    return bytes(table)


_CRC_TABLE = _crc8_maxim_table()


def crc8_maxim(data: bytes | bytearray | memoryview) -> int:
    """CRC-8/MAXIM (Dallas 1-Wire): reflected polynomial 0x8C, initial value 0, no final xor."""
    crc = 0
    table = _CRC_TABLE
    for b in data:
        crc = table[crc ^ b]
    return crc


def encode_frame(func: int, data: bytes | bytearray = b"") -> bytes:
    if not 0 <= func <= 0xFF:
        raise ProtocolError(f"function {func} is not a byte")
    if len(data) > MAX_DATA:
        raise ProtocolError(f"frame data of {len(data)} bytes is longer than {MAX_DATA}")
    body = bytes((func, len(data))) + bytes(data)
    return HEADER + body + bytes((crc8_maxim(body),))


@dataclass(frozen=True)
class Packet:
    """A decoded frame: its function and data (header, length and checksum stripped)."""

    func: int
    data: bytes

    def encode(self) -> bytes:
        return encode_frame(self.func, self.data)


# --- the streaming decoder --------------------------------------------------------------------------

@dataclass(frozen=True)
class DecodeEvent:
    """Something the decoder threw away. ``kind``: "crc" (checksum mismatch), "function" (function byte out
    of range), "length" (LEN above the decoder's limit) or "stalled" (a header whose frame never completed,
    given up by :meth:`FrameDecoder.flush`). ``offset`` counts bytes from the start of the stream."""

    kind: str
    offset: int
    func: int
    length: int


@dataclass
class DecoderStats:
    packets: int = 0
    crc_errors: int = 0
    bad_functions: int = 0
    too_long: int = 0
    stalled: int = 0
    bytes_in: int = 0
    bytes_discarded: int = 0  # bytes that ended up in no packet

    @property
    def errors(self) -> int:
        return self.crc_errors + self.bad_functions + self.too_long + self.stalled


class FrameDecoder:
    """Feed it bytes as they arrive; it returns the complete, checksum-valid packets. It never raises.

    Resynchronisation: when a header (``AA 55``) turns out to be bogus - a checksum mismatch, a function
    byte above ``max_func``, a length above ``max_len`` - scanning resumes at the byte after that header's
    0xAA, not after the frame it announced. Garbage that happens to contain ``AA 55`` with a large length
    can therefore not swallow a real frame that follows it: once the bogus frame's checksum fails, the real
    frame inside it is found. A bogus header whose announced frame never completes holds the bytes after
    it until :meth:`flush` gives up on it (the driver does so when a reply is overdue, the emulator when the
    line has gone quiet in the middle of a frame).

    Every discarded header is counted in :attr:`stats` and the latest ones are kept in :attr:`events`.
    """

    def __init__(self, max_len: int = MAX_DATA, max_func: int = MAX_FUNC, keep_events: int = 64) -> None:
        self.max_len = max_len
        self.max_func = max_func
        self.stats = DecoderStats()
        self.events: deque[DecodeEvent] = deque(maxlen=keep_events)
        self._buf = bytearray()
        self._base = 0  # stream offset of _buf[0]

    @property
    def pending(self) -> int:
        """Bytes held back, waiting for the rest of a frame."""
        return len(self._buf)

    def reset(self) -> None:
        self.stats.bytes_discarded += len(self._buf)
        self._base += len(self._buf)
        self._buf.clear()

    def feed(self, data: bytes | bytearray | memoryview) -> list[Packet]:
        self.stats.bytes_in += len(data)
        self._buf += data
        return self._scan()

    def flush(self) -> list[Packet]:
        """Give up on the frame being waited for: its header is treated as bogus (scanning resumes after
        its 0xAA), until nothing is left waiting. At the end of a stream, or when a reply is overdue."""
        out: list[Packet] = []
        while self._buf:
            buf = self._buf
            if len(buf) >= 4 and buf[0] == 0xAA and buf[1] == 0x55:
                self._event("stalled", 0, buf[2], buf[3])
                self.stats.stalled += 1
            self._drop(1)
            out += self._scan()
        return out

    def _event(self, kind: str, i: int, func: int, length: int) -> None:
        self.events.append(DecodeEvent(kind, self._base + i, func, length))

    def _drop(self, n: int) -> None:
        del self._buf[:n]
        self._base += n
        self.stats.bytes_discarded += n

    def _scan(self) -> list[Packet]:
        buf = self._buf
        n = len(buf)
        out: list[Packet] = []
        stats = self.stats
        pos = 0  # everything before pos is consumed (packed into a packet or discarded)
        discarded = 0
        while True:
            i = buf.find(HEADER, pos)
            if i < 0:
                # Keep a trailing 0xAA: it may be the start of the next header.
                keep = n - 1 if n > pos and buf[n - 1] == 0xAA else n
                discarded += keep - pos
                pos = keep
                break
            discarded += i - pos
            pos = i
            if n - i < 4:
                break
            func, length = buf[i + 2], buf[i + 3]
            if func > self.max_func:
                stats.bad_functions += 1
                self._event("function", i, func, length)
                pos, discarded = i + 1, discarded + 1
                continue
            if length > self.max_len:
                stats.too_long += 1
                self._event("length", i, func, length)
                pos, discarded = i + 1, discarded + 1
                continue
            end = i + 5 + length
            if end > n:
                break
            if crc8_maxim(memoryview(buf)[i + 2:end - 1]) != buf[end - 1]:
                stats.crc_errors += 1
                self._event("crc", i, func, length)
                pos, discarded = i + 1, discarded + 1
                continue
            out.append(Packet(func, bytes(buf[i + 4:end - 1])))
            stats.packets += 1
            pos = end
        stats.bytes_discarded += discarded
        del buf[:pos]
        self._base += pos
        return out


# --- commands (host -> board) -----------------------------------------------------------------------

def _check(value: int, lo: int, hi: int, what: str) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or not lo <= value <= hi:
        raise ProtocolError(f"{what} must be an integer in {lo}..{hi} (got {value!r})")


def _unpack(fmt: str, data: bytes, what: str) -> tuple:
    if len(data) != struct.calcsize(fmt):
        raise ProtocolError(f"{what}: expected {struct.calcsize(fmt)} data bytes, got {len(data)} ({data.hex(' ')})")
    return struct.unpack(fmt, data)


class _Command:
    func: ClassVar[int]

    def to_data(self) -> bytes:
        raise NotImplementedError

    def encode(self) -> bytes:
        """The whole frame, ready for the wire."""
        return encode_frame(self.func, self.to_data())

    def packet(self) -> Packet:
        return Packet(self.func, self.to_data())


@dataclass(frozen=True)
class ServoMove(_Command):
    """Move servos to positions (pulses) over ``duration_ms``; each ramps linearly from where it is."""

    duration_ms: int
    positions: tuple[tuple[int, int], ...]  # (servo id, position)
    func: ClassVar[int] = Func.BUS_SERVO
    MAX_SERVOS: ClassVar[int] = (MAX_DATA - 4) // 3

    def __post_init__(self) -> None:
        object.__setattr__(self, "positions", tuple((int(i), int(p)) for i, p in self.positions))
        _check(self.duration_ms, 0, 0xFFFF, "move duration (ms)")
        if not 1 <= len(self.positions) <= self.MAX_SERVOS:
            raise ProtocolError(f"a move takes 1..{self.MAX_SERVOS} servos (got {len(self.positions)})")
        for sid, pos in self.positions:
            _check(sid, 0, 0xFF, "servo id")
            _check(pos, 0, 0xFFFF, f"position of servo {sid}")

    def to_data(self) -> bytes:
        out = struct.pack("<BHB", Sub.MOVE, self.duration_ms, len(self.positions))
        return out + b"".join(struct.pack("<BH", sid, pos) for sid, pos in self.positions)

    @classmethod
    def from_data(cls, data: bytes) -> ServoMove:
        if len(data) < 4 or (len(data) - 4) % 3 or data[3] != (len(data) - 4) // 3:
            raise ProtocolError(f"malformed bus-servo move ({data.hex(' ')})")
        _, duration_ms, count = struct.unpack_from("<BHB", data)
        return cls(duration_ms, tuple(struct.unpack_from("<BH", data, 4 + 3 * k) for k in range(count)))


@dataclass(frozen=True)
class ServoStop(_Command):
    """Stop the listed servos where they are."""

    servo_ids: tuple[int, ...]
    func: ClassVar[int] = Func.BUS_SERVO

    def __post_init__(self) -> None:
        object.__setattr__(self, "servo_ids", tuple(int(i) for i in self.servo_ids))
        if not 1 <= len(self.servo_ids) <= MAX_DATA - 2:
            raise ProtocolError(f"a stop takes 1..{MAX_DATA - 2} servos (got {len(self.servo_ids)})")
        for sid in self.servo_ids:
            _check(sid, 0, 0xFF, "servo id")

    def to_data(self) -> bytes:
        return bytes((Sub.STOP, len(self.servo_ids), *self.servo_ids))

    @classmethod
    def from_data(cls, data: bytes) -> ServoStop:
        if len(data) < 2 or data[1] != len(data) - 2:
            raise ProtocolError(f"malformed bus-servo stop ({data.hex(' ')})")
        return cls(tuple(data[2:]))


@dataclass(frozen=True)
class ServoRead(_Command):
    """Ask one servo for a value; ``sub`` is one of the READ_* sub-commands. The board answers with a
    :class:`ServoReply`."""

    sub: Sub
    servo_id: int
    func: ClassVar[int] = Func.BUS_SERVO

    def __post_init__(self) -> None:
        if self.sub not in READ_SUBS:
            raise ProtocolError(f"sub-command {int(self.sub):#04x} is not a read")
        object.__setattr__(self, "sub", Sub(self.sub))
        _check(self.servo_id, 0, 0xFF, "servo id")

    def to_data(self) -> bytes:
        return bytes((self.sub, self.servo_id))

    @classmethod
    def from_data(cls, data: bytes) -> ServoRead:
        sub, servo_id = _unpack("<BB", data, "bus-servo read")
        return cls(Sub(sub), servo_id)


@dataclass(frozen=True)
class ServoTorque(_Command):
    """Torque on (the servo holds its position) or off (limp). 0x0C is on, 0x0B is off (jetarm.md; the
    vendor's driver has the two swapped)."""

    servo_id: int
    on: bool
    func: ClassVar[int] = Func.BUS_SERVO

    def __post_init__(self) -> None:
        _check(self.servo_id, 0, 0xFF, "servo id")
        object.__setattr__(self, "on", bool(self.on))

    def to_data(self) -> bytes:
        return bytes((Sub.TORQUE_ON if self.on else Sub.TORQUE_OFF, self.servo_id))

    @classmethod
    def from_data(cls, data: bytes) -> ServoTorque:
        sub, servo_id = _unpack("<BB", data, "bus-servo torque")
        return cls(servo_id, sub == Sub.TORQUE_ON)


@dataclass(frozen=True)
class ServoWriteId(_Command):
    """Give the servo now answering to ``servo_id`` (254: the lone servo on the bus) the id ``new_id``."""

    servo_id: int
    new_id: int
    func: ClassVar[int] = Func.BUS_SERVO

    def __post_init__(self) -> None:
        _check(self.servo_id, 0, 0xFF, "servo id")
        _check(self.new_id, 0, 253, "new servo id")

    def to_data(self) -> bytes:
        return bytes((Sub.WRITE_ID, self.servo_id, self.new_id))

    @classmethod
    def from_data(cls, data: bytes) -> ServoWriteId:
        _, servo_id, new_id = _unpack("<BBB", data, "bus-servo write id")
        return cls(servo_id, new_id)


@dataclass(frozen=True)
class ServoSetOffset(_Command):
    """Trim a servo's zero by ``offset`` pulses (-128..127 on the wire; the servos accept -125..125).
    It holds until power-off unless saved with :class:`ServoSaveOffset`."""

    servo_id: int
    offset: int
    func: ClassVar[int] = Func.BUS_SERVO

    def __post_init__(self) -> None:
        _check(self.servo_id, 0, 0xFF, "servo id")
        _check(self.offset, -128, 127, "offset")

    def to_data(self) -> bytes:
        return struct.pack("<BBb", Sub.SET_OFFSET, self.servo_id, self.offset)

    @classmethod
    def from_data(cls, data: bytes) -> ServoSetOffset:
        _, servo_id, offset = _unpack("<BBb", data, "bus-servo set offset")
        return cls(servo_id, offset)


@dataclass(frozen=True)
class ServoSaveOffset(_Command):
    servo_id: int
    func: ClassVar[int] = Func.BUS_SERVO

    def __post_init__(self) -> None:
        _check(self.servo_id, 0, 0xFF, "servo id")

    def to_data(self) -> bytes:
        return bytes((Sub.SAVE_OFFSET, self.servo_id))

    @classmethod
    def from_data(cls, data: bytes) -> ServoSaveOffset:
        _, servo_id = _unpack("<BB", data, "bus-servo save offset")
        return cls(servo_id)


@dataclass(frozen=True)
class ServoSetAngleLimit(_Command):
    """The servo refuses to go outside ``low..high`` pulses."""

    servo_id: int
    low: int
    high: int
    func: ClassVar[int] = Func.BUS_SERVO

    def __post_init__(self) -> None:
        _check(self.servo_id, 0, 0xFF, "servo id")
        _check(self.low, 0, 0xFFFF, "low angle limit")
        _check(self.high, 0, 0xFFFF, "high angle limit")

    def to_data(self) -> bytes:
        return struct.pack("<BBHH", Sub.SET_ANGLE_LIMIT, self.servo_id, self.low, self.high)

    @classmethod
    def from_data(cls, data: bytes) -> ServoSetAngleLimit:
        _, servo_id, low, high = _unpack("<BBHH", data, "bus-servo set angle limit")
        return cls(servo_id, low, high)


@dataclass(frozen=True)
class Buzzer(_Command):
    """Beep ``repeat`` times: ``freq_hz`` for ``on_ms``, then silence for ``off_ms``."""

    freq_hz: int
    on_ms: int
    off_ms: int
    repeat: int = 1
    func: ClassVar[int] = Func.BUZZER

    def __post_init__(self) -> None:
        for name in ("freq_hz", "on_ms", "off_ms", "repeat"):
            _check(getattr(self, name), 0, 0xFFFF, f"buzzer {name}")

    def to_data(self) -> bytes:
        return struct.pack("<HHHH", self.freq_hz, self.on_ms, self.off_ms, self.repeat)

    @classmethod
    def from_data(cls, data: bytes) -> Buzzer:
        return cls(*_unpack("<HHHH", data, "buzzer"))


@dataclass(frozen=True)
class Led(_Command):
    """Blink LED ``led_id`` ``repeat`` times: on for ``on_ms``, off for ``off_ms``."""

    led_id: int
    on_ms: int
    off_ms: int
    repeat: int = 1
    func: ClassVar[int] = Func.LED

    def __post_init__(self) -> None:
        _check(self.led_id, 0, 0xFF, "LED id")
        for name in ("on_ms", "off_ms", "repeat"):
            _check(getattr(self, name), 0, 0xFFFF, f"LED {name}")

    def to_data(self) -> bytes:
        return struct.pack("<BHHH", self.led_id, self.on_ms, self.off_ms, self.repeat)

    @classmethod
    def from_data(cls, data: bytes) -> Led:
        return cls(*_unpack("<BHHH", data, "LED"))


Command = (ServoMove | ServoStop | ServoRead | ServoTorque | ServoWriteId | ServoSetOffset | ServoSaveOffset
           | ServoSetAngleLimit | Buzzer | Led)

_BUS_SERVO_DECODERS = {
    Sub.MOVE: ServoMove.from_data,
    Sub.STOP: ServoStop.from_data,
    Sub.TORQUE_OFF: ServoTorque.from_data,
    Sub.TORQUE_ON: ServoTorque.from_data,
    Sub.WRITE_ID: ServoWriteId.from_data,
    Sub.SET_OFFSET: ServoSetOffset.from_data,
    Sub.SAVE_OFFSET: ServoSaveOffset.from_data,
    Sub.SET_ANGLE_LIMIT: ServoSetAngleLimit.from_data,
    **{sub: ServoRead.from_data for sub in READ_SUBS},
}


def decode_command(packet: Packet) -> Command:
    """A packet the host sent (what the board, or the emulator, receives) -> the command."""
    data = packet.data
    if packet.func == Func.BUS_SERVO:
        if not data:
            raise ProtocolError("empty bus-servo frame")
        decoder = _BUS_SERVO_DECODERS.get(data[0])
        if decoder is None:
            raise ProtocolError(f"unknown bus-servo sub-command {data[0]:#04x}")
        return decoder(data)
    if packet.func == Func.BUZZER:
        return Buzzer.from_data(data)
    if packet.func == Func.LED:
        return Led.from_data(data)
    raise ProtocolError(f"function {packet.func} is not a command this package sends")


# --- replies (board -> host) ------------------------------------------------------------------------

@dataclass(frozen=True)
class ServoReply:
    """The board's answer to a :class:`ServoRead`: ``status`` 0 means the servo answered; ``value`` is an int,
    or (low, high) for angle limits."""

    servo_id: int
    sub: Sub
    status: int
    value: int | tuple[int, int]

    def __post_init__(self) -> None:
        if self.sub not in READ_SUBS:
            raise ProtocolError(f"sub-command {int(self.sub):#04x} is not a read")
        object.__setattr__(self, "sub", Sub(self.sub))
        _check(self.servo_id, 0, 0xFF, "servo id")
        _check(self.status, -128, 127, "reply status")
        if isinstance(self.value, list):
            object.__setattr__(self, "value", tuple(self.value))

    @property
    def ok(self) -> bool:
        return self.status == 0

    def to_data(self) -> bytes:
        value = self.value if isinstance(self.value, tuple) else (self.value,)
        try:
            packed = struct.pack(READ_VALUE_FORMAT[self.sub], *value)
        except struct.error as exc:
            raise ProtocolError(f"value {self.value!r} does not fit a {self.sub.name} reply: {exc}") from None
        return struct.pack("<BBb", self.servo_id, self.sub, self.status) + packed

    def encode(self) -> bytes:
        return encode_frame(Func.BUS_SERVO, self.to_data())

    @classmethod
    def from_data(cls, data: bytes) -> ServoReply:
        if len(data) < 3 or data[1] not in READ_VALUE_FORMAT:
            raise ProtocolError(f"malformed bus-servo reply ({data.hex(' ')})")
        sub = Sub(data[1])
        fields = _unpack("<BBb" + READ_VALUE_FORMAT[sub][1:], data, f"{sub.name} reply")
        servo_id, _, status, *value = fields
        return cls(servo_id, sub, status, value[0] if len(value) == 1 else tuple(value))


@dataclass(frozen=True)
class BatteryReport:
    """The board reports its supply voltage now and then, unasked."""

    millivolts: int

    def __post_init__(self) -> None:
        _check(self.millivolts, 0, 0xFFFF, "battery millivolts")

    def to_data(self) -> bytes:
        return struct.pack("<BH", SYS_BATTERY, self.millivolts)

    def encode(self) -> bytes:
        return encode_frame(Func.SYS, self.to_data())


Reply = ServoReply | BatteryReport


def decode_reply(packet: Packet) -> Reply:
    """A packet the board sent -> the reply. Anything else (keys, IMU, gamepad, ...) is a ProtocolError;
    the driver ignores those."""
    if packet.func == Func.BUS_SERVO:
        return ServoReply.from_data(packet.data)
    if packet.func == Func.SYS and packet.data[:1] == bytes((SYS_BATTERY,)):
        (mv,) = _unpack("<H", packet.data[1:], "battery report")
        return BatteryReport(mv)
    raise ProtocolError(f"function {packet.func} frame ({packet.data.hex(' ')}) is not a reply this package reads")


__all__ = [
    "BROADCAST_ID", "BatteryReport", "Buzzer", "Command", "DecodeEvent", "DecoderStats", "FrameDecoder", "Func",
    "HEADER", "Led", "MAX_DATA", "Packet", "ProtocolError", "READ_SUBS", "READ_VALUE_FORMAT", "Reply",
    "ServoMove", "ServoRead", "ServoReply", "ServoSaveOffset", "ServoSetAngleLimit", "ServoSetOffset",
    "ServoStop", "ServoTorque", "ServoWriteId", "Sub", "crc8_maxim", "decode_command", "decode_reply",
    "encode_frame",
]
