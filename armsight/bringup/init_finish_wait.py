"""Waiting for another process's nodes before an app starts, as the course's apps wait for the vendor's.

The course's programs call each node's ``init_finish`` (std_srvs/srv/Trigger) until it answers success
before they move anything; ``--robot remote`` does so for ``armsight bringup``'s nodes and ``--robot ros2``
(also under the calibration commands) for the vendor's driver. Both go through :func:`wait_init_finish`;
:func:`wait_until` is the bounded wait under it (a router to link, the first servo states, the first image).
A wait that lasts is said once, and one that runs out ends in the caller's own error, naming what did not
answer.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

TRIGGER = "std_srvs/srv/Trigger"
NOTE_AFTER_S = 1.0  # a wait longer than this is said
POLL_S = 0.02
CALL_TIMEOUT_S = 2.0  # one init_finish call; a node still starting is called again


def wait_until(what: str, ready: Callable[[], bool], timeout: float, say: Callable[[str], None],
               fail: Callable[[], BaseException], started: float | None = None) -> None:
    """Poll ``ready`` until it is true; after ``NOTE_AFTER_S`` say what is waited for (once); after
    ``timeout`` seconds raise ``fail()``. Both count from ``started`` (``time.monotonic()``; default now)."""
    started = time.monotonic() if started is None else started
    noted = False
    while not ready():
        waited = time.monotonic() - started
        if waited > timeout:
            raise fail()
        if not noted and waited > NOTE_AFTER_S:
            say(f"waiting for {what} (at most {timeout:g} s)")
            noted = True
        time.sleep(POLL_S)


def wait_init_finish(node, names: Iterable[str], timeout: float, say: Callable[[str], None],
                     fail: Callable[[str], BaseException], call_timeout: float = CALL_TIMEOUT_S) -> None:
    """Call each ``init_finish`` service in ``names``, in order, until it answers success.

    ``node`` is a :class:`armsight.transport.zenoh.session.ZenohNode`; ``timeout`` bounds the whole wait
    (every name), and ``fail(name)`` is raised for the first that has not answered success by then. A
    server not there yet, a call with no reply and an answer of ``success: false`` are all waited through.
    """
    from armsight.transport.zenoh.session import ServiceError
    from armsight.wire import deserialize, serialize, service_class, type_hash

    srv = service_class(TRIGGER)
    request = serialize(srv.Request())
    started = time.monotonic()
    for name in names:
        client = node.create_client(name, TRIGGER, type_hash(TRIGGER), timeout=call_timeout)

        def answered(client=client) -> bool:
            if not client.service_is_ready():
                return False
            try:
                reply = client.call(request)
            except ServiceError:
                return False
            return bool(deserialize(reply.payload, srv.Response.TYPE_NAME).success)

        try:
            wait_until(name, answered, timeout, say, lambda name=name: fail(name), started)
        finally:
            client.close()
