"""A TCP proxy on loopback for fault tests: it forwards to one target and can drop the network on demand.

``TcpProxy(target_port)`` listens on ``127.0.0.1`` at a free port (``endpoint`` is its Zenoh form) and copies
bytes both ways between every accepted connection and a fresh one to the target. ``cut(seconds)`` plays a
network that drops: every connection it carries is reset at once and, for ``seconds``, any new one is reset as
soon as it is accepted (a peer's reconnection attempts fail as they would on a dead link); then it forwards
again. Threads only; it never binds or connects anywhere but loopback.
"""

from __future__ import annotations

import socket
import struct
import threading
import time


def _reset(sock: socket.socket) -> None:
    """Break the link now: the far end sees it end (then an RST, SO_LINGER 0), not a clean goodbye.

    ``shutdown`` comes first because a plain ``close`` does not end a socket another thread is blocked
    reading (a pump): Linux keeps it open until that read returns, and the far end would hear nothing."""
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    except OSError:
        pass
    try:
        sock.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass
    try:
        sock.close()
    except OSError:
        pass


class TcpProxy:
    """See the module docstring. ``close`` stops it and resets whatever it still carries."""

    def __init__(self, target_port: int, target_host: str = "127.0.0.1") -> None:
        if target_host not in ("127.0.0.1", "localhost"):
            raise ValueError("the test proxy forwards on loopback only")
        self.target = (target_host, target_port)
        self._server = socket.create_server(("127.0.0.1", 0))
        self._server.settimeout(0.2)  # accept() wakes to see close(): closing alone does not wake it on Linux
        self.port = self._server.getsockname()[1]
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self._lock = threading.Lock()
        self._pairs: list[tuple[socket.socket, socket.socket]] = []
        self._down_until = 0.0
        self._closed = False
        self.accepted = 0  # connections forwarded
        self.refused = 0  # connections reset because the network was down
        self.cuts = 0
        self._thread = threading.Thread(target=self._accept, name="tcp-proxy", daemon=True)
        self._thread.start()

    @property
    def down(self) -> bool:
        return time.monotonic() < self._down_until

    def connections(self) -> int:
        with self._lock:
            return len(self._pairs)

    def cut(self, seconds: float) -> None:
        """Reset every connection now and refuse new ones for ``seconds``; returns at once."""
        with self._lock:
            self._down_until = time.monotonic() + float(seconds)
            pairs, self._pairs = self._pairs, []
            self.cuts += 1
        for a, b in pairs:
            _reset(a)
            _reset(b)

    def _accept(self) -> None:
        while not self._closed:
            try:
                client, _ = self._server.accept()
            except TimeoutError:
                continue
            except OSError:
                return  # closed
            client.settimeout(None)
            if self._closed or self.down:
                self.refused += 1
                _reset(client)
                continue
            try:
                upstream = socket.create_connection(self.target, timeout=5.0)
                upstream.settimeout(None)
            except OSError:
                _reset(client)  # the target is not there (a router restarting): as a dead link
                continue
            for s in (client, upstream):
                s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            with self._lock:
                self._pairs.append((client, upstream))
                self.accepted += 1
            for src, dst in ((client, upstream), (upstream, client)):
                threading.Thread(target=self._pump, args=(src, dst), name="tcp-proxy-pump", daemon=True).start()

    def _pump(self, src: socket.socket, dst: socket.socket) -> None:
        try:
            while True:
                data = src.recv(65536)
                if not data:
                    break
                dst.sendall(data)
        except OSError:
            pass  # reset by cut() or by either end
        # One side ended: end the other too, so neither end waits on a half-open link.
        with self._lock:
            for pair in list(self._pairs):
                if src in pair:
                    self._pairs.remove(pair)
        for s in (src, dst):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            try:
                s.close()
            except OSError:
                pass

    def close(self) -> None:
        self._closed = True
        try:
            self._server.close()
        except OSError:
            pass
        self.cut(0.0)
        self._thread.join(5)

    def __enter__(self) -> TcpProxy:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()
