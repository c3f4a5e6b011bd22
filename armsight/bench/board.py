"""controller protocol against the board emulator, decoder fuzz: armsight bench board [--json].

Three measurements, all over pseudo-terminals:

- ``moves_per_s``: move frames (all six servos) the driver sends and the emulator decodes and applies per
  second (a read at the end proves the emulator has handled them all);
- ``read_roundtrip_ms_median``: one position read, request to reply, through the driver;
- the fuzz: ``fuzz_frames`` random and corrupted frames (random bytes rich in 0xAA/0x55, random frames with
  valid checksums, decoy frames with a flipped bit, a truncated tail, a bogus length, a doubled header, an
  inserted byte) with ``fuzz_valid_sent`` valid frames interleaved, streamed through a pty in random chunks
  into a :class:`FrameDecoder`. A valid frame is a bus-servo move whose positions carry its sequence number
  and a signature no decoy carries, so a corrupted frame cannot pass for one; ``fuzz_valid_decoded``
  counts the distinct sequence numbers decoded. Required: the decoder never raises and the two are equal.

  A garbage header can announce a length that reaches into the valid frame after it; the decoder then
  resumes after that header's 0xAA once its checksum fails, and finds the valid frame. Only when such a
  header's checksum happens to be right (1 in 256) is the stream truly ambiguous - no decoder could tell
  that frame from a real one - so the generator changes that header's 0xAA and counts it
  (``fuzz_ambiguous_removed``).
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import threading
import time
import tty

from armsight.devices.protocol import (
    MAX_FUNC,
    FrameDecoder,
    Func,
    ProtocolError,
    ServoMove,
    crc8_maxim,
    decode_command,
    encode_frame,
)
from armsight.figures import print_figures

SIGNATURE = ((250, 0xC0DE), (251, 0xF00D))  # carried by the counted frames only
DECOY_SIGNATURE = ((250, 0xDEAD), (251, 0xBEEF))
_NOT_HEADER = [b for b in range(256) if b not in (0xAA, 0x55)]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--moves", type=int, default=2000, help="move frames for moves_per_s (default 2000)")
    parser.add_argument("--reads", type=int, default=500, help="position reads for the round trip (default 500)")
    parser.add_argument("--fuzz-frames", type=int, default=100_000, help="random and corrupted frames (100000)")
    parser.add_argument("--seed", type=int, default=0)


# --- the fuzz stream --------------------------------------------------------------------------------

def valid_move(seq: int) -> ServoMove:
    return ServoMove(20 + seq % 30_000, ((1, seq % 1000), (2, seq // 1000 % 1000), (3, seq // 1_000_000 % 1000),
                                          *SIGNATURE))


def valid_seq(command: object) -> int | None:
    """The sequence number of a counted frame, or None for anything else."""
    if not isinstance(command, ServoMove) or command.positions[3:] != SIGNATURE or len(command.positions) != 5:
        return None
    (_, a), (_, b), (_, c) = command.positions[:3]
    seq = a + 1000 * b + 1_000_000 * c
    return seq if valid_move(seq) == command else None


def _junk(rng: random.Random) -> bytes:
    """One random or corrupted frame."""
    kind = rng.randrange(7)
    if kind == 0:  # random bytes, rich in header bytes
        return bytes(rng.choice((0xAA, 0x55, 0xAA, rng.randrange(256))) for _ in range(rng.randrange(1, 24)))
    if kind == 1:  # a random frame with a valid checksum (any function, also ones the decoder rejects)
        return encode_frame(rng.randrange(256) if rng.random() < 0.2 else rng.randrange(MAX_FUNC + 1),
                            rng.randbytes(rng.randrange(0, 40)))
    decoy = bytearray(ServoMove(rng.randrange(0xFFFF), (*((rng.randrange(256), rng.randrange(0xFFFF))
                                                         for _ in range(rng.randrange(0, 4))),
                                                       *DECOY_SIGNATURE)).encode())
    if kind == 2:  # one flipped bit after the header
        i = rng.randrange(2, len(decoy))
        decoy[i] ^= 1 << rng.randrange(8)
    elif kind == 3:  # cut short
        del decoy[rng.randrange(3, len(decoy)):]
    elif kind == 4:  # a bogus length, often a long one
        decoy[3] = rng.choice((rng.randrange(256), rng.randrange(100, 256), 255))
    elif kind == 5:  # the header twice
        decoy[0:0] = b"\xaa\x55"
    else:  # a byte inserted in the body
        decoy.insert(rng.randrange(2, len(decoy)), rng.randrange(256))
    return bytes(decoy)


def fuzz_stream(n_junk: int, seed: int = 0, junk_per_valid: tuple[int, int] = (1, 6)) -> tuple[bytes, int, int]:
    """(stream, valid frames in it, ambiguous headers removed): ``n_junk`` random and corrupted frames with
    a valid frame after every 1..6 of them (and one at the very start and end)."""
    rng = random.Random(seed)
    stream = bytearray()
    valid_spans: list[tuple[int, int]] = []  # (start, end) of each valid frame
    junk_left = n_junk
    seq = 0
    while True:
        frame = valid_move(seq).encode()
        valid_spans.append((len(stream), len(stream) + len(frame)))
        stream += frame
        seq += 1
        if junk_left == 0:
            break
        for _ in range(min(junk_left, rng.randint(*junk_per_valid))):
            stream += _junk(rng)
            junk_left -= 1
    removed = _remove_ambiguous(stream, valid_spans, rng)
    return bytes(stream), seq, removed


def _remove_ambiguous(stream: bytearray, valid_spans: list[tuple[int, int]], rng: random.Random) -> int:
    """Change the 0xAA of every garbage header whose frame reaches into a valid frame and whose checksum is
    right (the only case no decoder can resolve). Last gap first: a change to a gap alters only frames that
    start before it, which are checked afterwards."""
    removed = 0
    n = len(stream)
    for k in range(len(valid_spans) - 1, 0, -1):
        gap_start, gap_end = valid_spans[k - 1][1], valid_spans[k][0]
        i = gap_start
        while True:
            i = stream.find(b"\xaa\x55", i, gap_end)
            if i < 0:
                break
            if i + 3 < n and stream[i + 2] <= MAX_FUNC:
                end = i + 5 + stream[i + 3]
                if gap_end < end <= n and crc8_maxim(stream[i + 2:end - 1]) == stream[end - 1]:
                    stream[i] = rng.choice(_NOT_HEADER)
                    removed += 1
                    i = gap_start  # the change alters the checksums of the headers before it: look again
                    continue
            i += 1
    return removed


def decode_fuzz(stream: bytes, seed: int = 0, through_pty: bool = True) -> dict:
    """Feed ``stream`` to a decoder (through a pty, in random chunks); count what comes out."""
    decoder = FrameDecoder()
    seen: set[int] = set()
    others = 0

    def take(packets: list) -> None:
        nonlocal others
        for p in packets:
            s = None
            if p.func == Func.BUS_SERVO:
                try:
                    s = valid_seq(decode_command(p))
                except ProtocolError:
                    pass
            if s is None:
                others += 1
            else:
                seen.add(s)

    rng = random.Random(seed + 1)
    t0 = time.perf_counter()
    if through_pty:
        master, slave = os.openpty()
        tty.setraw(slave)

        def writer() -> None:
            view = memoryview(stream)
            i = 0
            while i < len(view):
                i += os.write(master, view[i:i + rng.randint(1, 2048)])

        th = threading.Thread(target=writer, daemon=True)
        th.start()
        got = 0
        try:
            while got < len(stream):
                data = os.read(slave, 65536)
                got += len(data)
                take(decoder.feed(data))
        finally:
            th.join()
            os.close(master)
            os.close(slave)
    else:
        i = 0
        while i < len(stream):
            j = i + rng.randint(1, 2048)
            take(decoder.feed(stream[i:j]))
            i = j
    take(decoder.flush())
    return {"decoded": len(seen), "others": others, "stats": decoder.stats, "seconds": time.perf_counter() - t0}


# --- driver against the emulator --------------------------------------------------------------------

def bench_driver(moves: int, reads: int) -> dict:
    from armsight.bringup.real_world import open_board
    from armsight.devices.emulator import BoardEmulator
    from armsight.robot.profile_registry import get_profile

    profile = get_profile("jetarm")  # the protocol's numbers do not depend on the arm; the JetArm's servos
    ids = profile.all_servo_ids
    with BoardEmulator(ids, battery_period_s=None, profile=profile) as emu, \
            open_board(emu.port, servo_ids=ids, handle_sigint=False) as bus:
        bus.read_positions(ids)  # warm up
        before = emu.received
        t0 = time.perf_counter()
        for k in range(moves):
            bus.move(0.5, [(sid, 300 + (k * 7 + sid) % 400) for sid in ids])
        bus.read_position(ids[0])  # answered only after every move before it was handled
        moves_s = time.perf_counter() - t0
        handled = emu.received - before - 1
        times = []
        for _ in range(reads):
            t = time.perf_counter()
            bus.read_position(ids[0])
            times.append(time.perf_counter() - t)
    return {"moves_per_s": handled / moves_s, "moves_handled": handled,
            "read_roundtrip_ms_median": statistics.median(times) * 1000.0}


def run(moves: int = 2000, reads: int = 500, fuzz_frames: int = 100_000, seed: int = 0) -> dict:
    driver = bench_driver(moves, reads)
    stream, sent, removed = fuzz_stream(fuzz_frames, seed)
    fuzz = decode_fuzz(stream, seed)
    st = fuzz["stats"]
    return {
        "moves_per_s": round(driver["moves_per_s"], 1),
        "read_roundtrip_ms_median": round(driver["read_roundtrip_ms_median"], 3),
        "fuzz_frames": fuzz_frames,
        "fuzz_valid_decoded": fuzz["decoded"],
        "fuzz_valid_sent": sent,
        "fuzz_bytes": len(stream),
        "fuzz_other_frames_decoded": fuzz["others"],
        "fuzz_crc_errors": st.crc_errors,
        "fuzz_bad_headers": st.bad_functions + st.too_long + st.stalled,
        "fuzz_ambiguous_removed": removed,
        "fuzz_decode_mb_per_s": round(len(stream) / fuzz["seconds"] / 1e6, 2),
    }


def main(args: argparse.Namespace) -> int:
    result = run(args.moves, args.reads, args.fuzz_frames, args.seed)
    print_figures(result, args.json)
    ok = result["fuzz_valid_decoded"] == result["fuzz_valid_sent"]
    if not ok:
        print("FAIL: the decoder lost valid frames", flush=True)
    return 0 if ok else 1
