"""The 33-byte attachment against the three lines read off a live rmw_zenoh session."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from armsight.transport.zenoh.attachment import ATTACHMENT_SIZE, Attachment
from armsight.transport.zenoh.errors import WireFormatError

PUT = "0000000000000000" "004ae4a38b38f118" "10" "3ec0ff04fecf402786650180d8ebeda4"
REQUEST = "0100000000000000" "00d481d28c38f118" "10" "db2cecc10b6a4b63aaa4eccf6d26468e"
REPLY = "0100000000000000" "0016c1d28c38f118" "10" "db2cecc10b6a4b63aaa4eccf6d26468e"


def test_size_is_33():
    assert ATTACHMENT_SIZE == 33


def test_put_line_decodes_and_encodes_back():
    a = Attachment.decode(bytes.fromhex(PUT))
    assert a.sequence_number == 0  # a publisher's first sample
    assert a.source_timestamp_ns == int.from_bytes(bytes.fromhex("004ae4a38b38f118"), "little", signed=True)
    assert a.gid == bytes.fromhex("3ec0ff04fecf402786650180d8ebeda4")
    assert a.encode().hex() == PUT


def test_request_and_reply_lines():
    request = Attachment.decode(bytes.fromhex(REQUEST))
    reply = Attachment.decode(bytes.fromhex(REPLY))
    assert request.sequence_number == 1  # a client's first request
    assert request.encode().hex() == REQUEST
    # The reply carries the request's number and the client's GID, with the server's later timestamp.
    assert reply == request.reply_to(reply.source_timestamp_ns)
    assert reply.source_timestamp_ns > request.source_timestamp_ns
    assert request.reply_to(reply.source_timestamp_ns).encode().hex() == REPLY


def test_timestamps_are_nanoseconds_since_the_epoch():
    stamp = Attachment.decode(bytes.fromhex(PUT)).source_timestamp_ns
    assert 2020 < 1970 + stamp / 1e9 / 86400 / 365.25 < 2100


@pytest.mark.parametrize("data", [b"", bytes(32), bytes(34)])
def test_wrong_length_is_rejected(data):
    with pytest.raises(WireFormatError, match="33 bytes"):
        Attachment.decode(data)


def test_wrong_gid_length_byte_is_rejected():
    data = bytearray.fromhex(PUT)
    data[16] = 0x0F
    with pytest.raises(WireFormatError, match="GID length"):
        Attachment.decode(bytes(data))


def test_values_outside_the_fields_are_refused():
    with pytest.raises(ValueError):
        Attachment(-1, 0, bytes(16))
    with pytest.raises(ValueError):
        Attachment(0, 2**63, bytes(16))
    with pytest.raises(ValueError):
        Attachment(0, 0, bytes(8))


@given(st.integers(0, 2**64 - 1), st.integers(-(2**63), 2**63 - 1), st.binary(min_size=16, max_size=16))
def test_round_trip(seq, stamp, gid):
    a = Attachment(seq, stamp, gid)
    data = a.encode()
    assert len(data) == 33 and data[16] == 0x10
    assert Attachment.decode(data) == a
