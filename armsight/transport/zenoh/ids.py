"""Entity ids and GIDs of one session.

rmw_zenoh numbers a context's nodes and entities from one counter and derives each entity's 16-byte GID
from a hash of its liveliness key, which holds the session's Zenoh id, so GIDs differ across sessions and
restarts without any shared state. The hash here is BLAKE2b (the bytes are opaque to every peer).
"""

from __future__ import annotations

import hashlib
import itertools
import threading

from armsight.transport.zenoh.attachment import GID_SIZE


def gid_for(token_key: str) -> bytes:
    return hashlib.blake2b(token_key.encode(), digest_size=GID_SIZE).digest()


class EntityIds:
    """One counter for a session's nodes and entities, safe to call from any thread."""

    def __init__(self, start: int = 0) -> None:
        self._counter = itertools.count(start)
        self._lock = threading.Lock()

    def next(self) -> int:
        with self._lock:
            return next(self._counter)
