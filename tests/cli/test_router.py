"""``armsight router`` as a process: it says where it listens, serves a session, and closes on SIGTERM."""

import queue
import signal
import subprocess
import sys
import threading
import time

import pytest

from armsight.cli.main import main
from armsight.transport.zenoh.config import SessionSettings
from armsight.transport.zenoh.session import ZenohSession

WAIT_S = 30.0


def _lines(stream, out: queue.Queue) -> None:
    for line in stream:
        out.put(line)
    out.put(None)


def test_router_process_serves_sessions_and_stops_on_sigterm():
    proc = subprocess.Popen([sys.executable, "-m", "armsight", "router", "--listen", "tcp/127.0.0.1:0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=_lines, args=(proc.stdout, lines), daemon=True).start()
    try:
        first = lines.get(timeout=WAIT_S)
        assert first is not None, proc.stderr.read()
        # "armsight router: zid Z, listening on tcp/127.0.0.1:PORT": the port it bound, on loopback only
        zid = first.split("zid ", 1)[1].split(",", 1)[0]
        locators = first.rsplit("listening on ", 1)[1].strip().split(", ")
        assert len(locators) == 1 and locators[0].startswith("tcp/127.0.0.1:") and not locators[0].endswith(":0")
        with ZenohSession(SessionSettings.from_flags(connect=locators)) as session:
            deadline = time.monotonic() + WAIT_S
            while zid not in session.routers():
                assert time.monotonic() < deadline, "the session never reached the router"
                time.sleep(0.02)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=WAIT_S) == 143  # the CLI's exit for SIGTERM, after closing the router
        rest = []
        while (line := lines.get(timeout=WAIT_S)) is not None:
            rest.append(line)
        assert rest == ["armsight router: stopped\n"]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_bad_listen_endpoint_is_one_line_and_exit_2(capsys):
    assert main(["router", "--listen", "tcp/127.0.0.1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--listen" in err and "tcp/127.0.0.1" in err


def test_help_states_the_loopback_default(capsys):
    with pytest.raises(SystemExit):
        main(["router", "--help"])
    out = capsys.readouterr().out
    assert "tcp/127.0.0.1:7447" in out and "tcp/0.0.0.0:7447" in out
