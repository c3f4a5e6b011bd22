"""The fault tests' TCP proxy: it forwards both ways, a cut breaks every link at once and refuses new ones
for its length, and then it forwards again."""

import socket
import threading
import time

import pytest

from tests.support.tcp_proxy import TcpProxy

WAIT_S = 30.0


@pytest.fixture
def echo_server():
    server = socket.create_server(("127.0.0.1", 0))

    def serve(conn):
        with conn:
            while data := conn.recv(4096):
                conn.sendall(data)

    def accept():
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            threading.Thread(target=serve, args=(conn,), daemon=True).start()

    threading.Thread(target=accept, daemon=True).start()
    yield server.getsockname()[1]
    server.close()


def connect(proxy: TcpProxy) -> socket.socket:
    s = socket.create_connection(("127.0.0.1", proxy.port), timeout=WAIT_S)
    return s


def test_bytes_go_both_ways_a_cut_breaks_the_link_refuses_new_ones_then_forwards_again(echo_server):
    with TcpProxy(echo_server) as proxy:
        assert proxy.endpoint == f"tcp/127.0.0.1:{proxy.port}"
        a = connect(proxy)
        a.sendall(b"hello")
        assert a.recv(16) == b"hello"
        proxy.cut(1.0)
        with _ended_or_reset():
            got = a.recv(16)
            assert got == b""
        a.close()
        # The listening socket stays: the connection is made and reset at once. On a loaded machine the reset
        # can land before connect() returns, which then fails with EPIPE or ECONNRESET: the same refusal.
        try:
            b = connect(proxy)
        except (BrokenPipeError, ConnectionResetError):
            pass
        else:
            with _ended_or_reset():
                assert b.recv(16) == b""
            b.close()
        assert proxy.refused >= 1
        deadline = time.monotonic() + WAIT_S
        while proxy.down:
            assert time.monotonic() < deadline
            time.sleep(0.05)
        c = connect(proxy)
        c.sendall(b"again")
        assert c.recv(16) == b"again"
        c.close()
        assert proxy.cuts == 1 and proxy.accepted == 2


class _ended_or_reset:
    """A link that ended reads b'' or raises ConnectionResetError, depending on how the RST arrived."""

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        return exc_type is not None and issubclass(exc_type, ConnectionResetError)


def test_only_loopback_targets():
    with pytest.raises(ValueError, match="loopback"):
        TcpProxy(7447, target_host="10.0.0.1")
