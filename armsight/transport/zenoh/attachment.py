"""The 33-byte attachment rmw_zenoh puts on every sample, query and reply (it drops samples without one).

Layout, little-endian: u64 sequence number, i64 source timestamp in ns since the epoch, one byte 0x10 (the
GID's length), the 16-byte GID. A publisher numbers its samples from 0; a client numbers its requests from 1;
a reply repeats the request's sequence number and the client's GID with the server's own timestamp.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from armsight.transport.zenoh.errors import WireFormatError

GID_SIZE = 16
_LAYOUT = struct.Struct(f"<QqB{GID_SIZE}s")
ATTACHMENT_SIZE = _LAYOUT.size  # 33
_U64_MAX = 2**64 - 1
_I64_MIN, _I64_MAX = -(2**63), 2**63 - 1


@dataclass(frozen=True)
class Attachment:
    sequence_number: int
    source_timestamp_ns: int
    gid: bytes

    def __post_init__(self) -> None:
        if not 0 <= self.sequence_number <= _U64_MAX:
            raise ValueError(f"sequence number out of u64 range: {self.sequence_number}")
        if not _I64_MIN <= self.source_timestamp_ns <= _I64_MAX:
            raise ValueError(f"source timestamp out of i64 range: {self.source_timestamp_ns}")
        if len(self.gid) != GID_SIZE:
            raise ValueError(f"a GID is {GID_SIZE} bytes, got {len(self.gid)}")

    def encode(self) -> bytes:
        return _LAYOUT.pack(self.sequence_number, self.source_timestamp_ns, GID_SIZE, bytes(self.gid))

    @classmethod
    def decode(cls, data: bytes | bytearray | memoryview) -> Attachment:
        data = bytes(data)
        if len(data) != ATTACHMENT_SIZE:
            raise WireFormatError(f"an rmw_zenoh attachment is {ATTACHMENT_SIZE} bytes, got {len(data)}")
        seq, stamp, gid_len, gid = _LAYOUT.unpack(data)
        if gid_len != GID_SIZE:
            raise WireFormatError(f"attachment GID length byte is {gid_len}, expected {GID_SIZE}")
        return cls(seq, stamp, gid)

    def reply_to(self, server_timestamp_ns: int) -> Attachment:
        """The attachment of a reply to the request this attachment came with."""
        return Attachment(self.sequence_number, server_timestamp_ns, self.gid)
