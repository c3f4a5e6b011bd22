import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from armsight.devices.protocol import (
    READ_SUBS,
    BatteryReport,
    Buzzer,
    FrameDecoder,
    Func,
    Led,
    Packet,
    ProtocolError,
    ServoMove,
    ServoRead,
    ServoReply,
    ServoSaveOffset,
    ServoSetAngleLimit,
    ServoSetOffset,
    ServoStop,
    ServoTorque,
    ServoWriteId,
    Sub,
    crc8_maxim,
    decode_command,
    decode_reply,
    encode_frame,
)


def test_crc8_maxim_check_value():
    # The catalogue check value of CRC-8/MAXIM-DOW.
    assert crc8_maxim(b"123456789") == 0xA1
    assert crc8_maxim(b"") == 0


def test_jetarm_example_move_frame_byte_for_byte():
    frame = bytes.fromhex("AA 55 05 07 01 E8 03 01 01 F4 01 F5")
    assert ServoMove(1000, ((1, 500),)).encode() == frame
    (packet,) = FrameDecoder().feed(frame)
    assert decode_command(packet) == ServoMove(1000, ((1, 500),))


def test_jetarm_example_buzzer_frame_byte_for_byte():
    frame = bytes.fromhex("AA 55 02 08 6C 07 32 00 0A 00 01 00 E9")
    assert Buzzer(freq_hz=1900, on_ms=50, off_ms=10, repeat=1).encode() == frame
    (packet,) = FrameDecoder().feed(frame)
    assert decode_command(packet) == Buzzer(1900, 50, 10, 1)


def test_sub_commands_are_the_documented_bytes():
    assert ServoStop((1, 2)).to_data() == bytes([0x03, 2, 1, 2])
    assert ServoRead(Sub.READ_POSITION, 3).to_data() == bytes([0x05, 3])
    assert ServoRead(Sub.READ_VOLTAGE, 3).to_data() == bytes([0x07, 3])
    assert ServoRead(Sub.READ_TEMPERATURE, 3).to_data() == bytes([0x09, 3])
    assert ServoTorque(4, on=False).to_data() == bytes([0x0B, 4])
    assert ServoTorque(4, on=True).to_data() == bytes([0x0C, 4])
    assert ServoWriteId(254, 7).to_data() == bytes([0x10, 254, 7])
    assert ServoRead(Sub.READ_ID, 254).to_data() == bytes([0x12, 254])
    assert ServoSetOffset(2, -10).to_data() == bytes([0x20, 2, 0xF6])
    assert ServoRead(Sub.READ_OFFSET, 2).to_data() == bytes([0x22, 2])
    assert ServoSaveOffset(2).to_data() == bytes([0x24, 2])
    assert ServoSetAngleLimit(1, 100, 900).to_data() == bytes([0x30, 1, 100, 0, 0x84, 0x03])
    assert ServoRead(Sub.READ_ANGLE_LIMIT, 1).to_data() == bytes([0x32, 1])
    # A reply: id, sub-command, status, value (i16 LE).
    assert ServoReply(1, Sub.READ_POSITION, 0, -3).to_data() == bytes([1, 0x05, 0, 0xFD, 0xFF])


# --- round trips for every command ------------------------------------------------------------------

u8, u16 = st.integers(0, 0xFF), st.integers(0, 0xFFFF)
servo_id = u8
commands = st.one_of(
    st.builds(ServoMove, u16, st.lists(st.tuples(servo_id, u16), min_size=1, max_size=ServoMove.MAX_SERVOS)
              .map(tuple)),
    st.builds(ServoStop, st.lists(servo_id, min_size=1, max_size=253).map(tuple)),
    st.builds(ServoRead, st.sampled_from(sorted(READ_SUBS)), servo_id),
    st.builds(ServoTorque, servo_id, st.booleans()),
    st.builds(ServoWriteId, servo_id, st.integers(0, 253)),
    st.builds(ServoSetOffset, servo_id, st.integers(-128, 127)),
    st.builds(ServoSaveOffset, servo_id),
    st.builds(ServoSetAngleLimit, servo_id, u16, u16),
    st.builds(Buzzer, u16, u16, u16, u16),
    st.builds(Led, u8, u16, u16, u16),
)


# Drawing these examples (a stop frame names up to 253 servos, a stream up to 8 frames cut up to 10 times) is
# data-heavy, and on a loaded machine hypothesis's generation-time health check fails the test as "too slow"
# though nothing is wrong with the code under test: only that check is suppressed, and with no per-example
# deadline a stall on a busy CPU is not a failure either. Every other health check still applies.
under_load = settings(suppress_health_check=[HealthCheck.too_slow], deadline=None)


@st.composite
def replies(draw):
    sub = draw(st.sampled_from(sorted(READ_SUBS)))
    value = {
        Sub.READ_POSITION: st.integers(-0x8000, 0x7FFF), Sub.READ_VOLTAGE: u16, Sub.READ_TEMPERATURE: u8,
        Sub.READ_ID: u8, Sub.READ_OFFSET: st.integers(-128, 127), Sub.READ_ANGLE_LIMIT: st.tuples(u16, u16),
    }[sub]
    return ServoReply(draw(servo_id), sub, draw(st.integers(-128, 127)), draw(value))


@under_load
@given(commands)
def test_every_command_round_trips(cmd):
    frame = cmd.encode()
    assert frame[:2] == b"\xaa\x55" and frame[3] == len(frame) - 5
    (packet,) = FrameDecoder().feed(frame)
    assert packet == cmd.packet()
    assert decode_command(packet) == cmd


@under_load
@given(replies())
def test_every_reply_round_trips(reply):
    (packet,) = FrameDecoder().feed(reply.encode())
    assert decode_reply(packet) == reply


@under_load
@given(st.integers(0, 0xFFFF))
def test_battery_report_round_trips(mv):
    (packet,) = FrameDecoder().feed(BatteryReport(mv).encode())
    assert decode_reply(packet) == BatteryReport(mv)


@under_load
@given(st.lists(commands, min_size=1, max_size=8), st.data())
def test_a_stream_of_commands_decodes_whatever_the_chunking(cmds, data):
    stream = b"".join(c.encode() for c in cmds)
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=10)))
    dec, out, prev = FrameDecoder(), [], 0
    for c in [*cuts, len(stream)]:
        out += dec.feed(stream[prev:c])
        prev = c
    assert [decode_command(p) for p in out] == cmds
    assert dec.stats.errors == 0 and dec.pending == 0


def test_malformed_command_data_is_a_protocol_error():
    with pytest.raises(ProtocolError, match="unknown bus-servo sub-command 0x7f"):
        decode_command(Packet(Func.BUS_SERVO, b"\x7f\x01"))
    with pytest.raises(ProtocolError, match="malformed bus-servo move"):
        decode_command(Packet(Func.BUS_SERVO, bytes([0x01, 0xE8, 0x03, 2, 1, 0xF4, 0x01])))  # says 2, has 1
    with pytest.raises(ProtocolError, match="expected 8 data bytes"):
        decode_command(Packet(Func.BUZZER, b"\x00"))
    with pytest.raises(ProtocolError):
        ServoMove(70_000, ((1, 500),))
    with pytest.raises(ProtocolError):
        ServoRead(Sub.MOVE, 1)


# --- the streaming decoder: resynchronisation -------------------------------------------------------

MOVE = ServoMove(1000, ((1, 500),)).encode()
BEEP = Buzzer(1900, 50, 10, 1).encode()


def test_garbage_around_frames_is_skipped_and_counted():
    dec = FrameDecoder()
    out = dec.feed(b"\x00\x13\x55\xaa" + MOVE + b"\xaa\xaa\x55" + BEEP + b"\xff\xaa")
    assert out == [Packet(5, MOVE[4:-1]), Packet(2, BEEP[4:-1])]
    assert dec.pending == 1  # the trailing 0xAA may start a header
    # 4 before the move; "AA AA 55" before the beep, whose "AA 55" reads as a header with function 0xAA; FF
    assert dec.stats.bytes_discarded == 4 + 3 + 1
    assert dec.stats.bad_functions == 1


def test_bad_checksum_is_reported_not_raised_and_the_next_frame_decodes():
    bad = bytearray(MOVE)
    bad[-1] ^= 0xFF
    dec = FrameDecoder()
    assert dec.feed(bytes(bad) + BEEP) == [Packet(2, BEEP[4:-1])]
    assert dec.stats.crc_errors == 1
    assert [e.kind for e in dec.events] == ["crc"]


def test_a_bogus_length_cannot_swallow_the_frame_after_it():
    # A garbage header announcing 20 data bytes: the real frame lies inside its span. When its checksum
    # fails, scanning resumes after its 0xAA, not after the 25 bytes, and the real frame is found.
    garbage = b"\xaa\x55\x05\x14\x01"
    dec = FrameDecoder()
    out = dec.feed(garbage + MOVE + b"\x00" * 20)
    assert out == [Packet(5, MOVE[4:-1])]
    assert dec.stats.crc_errors == 1


def test_a_header_split_by_garbage_still_resyncs():
    dec = FrameDecoder()
    assert dec.feed(b"\xaa\x55\xaa\x55" + MOVE[2:]) == [Packet(5, MOVE[4:-1])]
    assert dec.stats.bad_functions == 1  # "AA 55 AA": 0xAA is no function


def test_a_header_that_never_completes_is_given_up_by_flush():
    dec = FrameDecoder(max_len=255)
    # LEN 200: the decoder waits for 200 bytes that never come, holding the real frame back...
    assert dec.feed(b"\xaa\x55\x05\xc8" + MOVE) == []
    # ...until flush gives up on that header.
    assert dec.flush() == [Packet(5, MOVE[4:-1])]
    assert dec.stats.stalled == 1 and dec.pending == 0


def test_a_length_above_the_limit_is_dropped_at_once():
    dec = FrameDecoder(max_len=64)
    assert dec.feed(b"\xaa\x55\x05\xc8" + MOVE) == [Packet(5, MOVE[4:-1])]
    assert dec.stats.too_long == 1


@under_load
@given(st.binary(max_size=600), st.binary(max_size=50))
def test_the_decoder_never_raises_on_any_bytes(junk, more):
    dec = FrameDecoder()
    dec.feed(junk)
    dec.feed(more)
    dec.flush()
    assert dec.pending == 0


@under_load
@given(st.binary(max_size=300).map(lambda b: b.replace(b"\xaa", b"")), commands, st.binary(max_size=300))
def test_a_frame_after_garbage_is_always_found(junk, cmd, tail):
    # Garbage without a 0xAA cannot hold a header; whatever follows the frame does not matter.
    dec = FrameDecoder()
    out = dec.feed(junk + cmd.encode() + tail) + dec.flush()
    assert cmd.packet() in out


def test_encode_frame_refuses_what_the_length_byte_cannot_say():
    assert encode_frame(Func.SYS, b"") == bytes([0xAA, 0x55, 0, 0, crc8_maxim(b"\x00\x00")])
    with pytest.raises(ProtocolError, match="longer than 255"):
        encode_frame(Func.OLED, bytes(256))
