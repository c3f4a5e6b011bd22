"""Split deployment over Zenoh, every part its own process (issue 12): a router on 127.0.0.1 at a free port,
``armsight bringup --sim`` (the world's nodes and the simulator, at the wall clock's pace, /clock), an app
with ``--robot remote``, and the ros2-style commands. Nothing leaves loopback.

Conditions are waited for with generous timeouts (a loaded 2-core machine). The one time compared is the
issue's own promise, read off the simulated clock: the arm stops within 2.5 s of its app being killed.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

from armsight.transport.zenoh.config import SessionSettings
from armsight.transport.zenoh.qos import IMAGE_QOS, Durability, QoSProfile
from armsight.transport.zenoh.session import ZenohSession
from armsight.wire import deserialize, type_hash

CLI = "import sys; from armsight.cli.main import main; sys.exit(main(sys.argv[1:]))"
WAIT_S = 300.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Proc:
    """``armsight ARGS`` as a child process; stdout and stderr lines collected as they come."""

    def __init__(self, *args: str) -> None:
        self.args = args
        self.proc = subprocess.Popen([sys.executable, "-c", CLI, *args], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        self.out: list[str] = []
        self.err: list[str] = []
        self._timed: list[tuple[float, str, str]] = []  # (wall time, stream, line): for ARMSIGHT_E2E_LOGS
        self._threads = [threading.Thread(target=self._read, args=(s, buf, name), daemon=True)
                         for s, buf, name in ((self.proc.stdout, self.out, "out"), (self.proc.stderr, self.err, "err"))]
        for t in self._threads:
            t.start()

    def _read(self, stream, buf: list[str], name: str) -> None:
        for line in stream:
            buf.append(line)
            self._timed.append((time.time(), name, line))

    def saw(self, pattern: str, stream: str = "out") -> re.Match | None:
        for line in list(self.out if stream == "out" else self.err):
            m = re.search(pattern, line)
            if m:
                return m
        return None

    def count(self, pattern: str) -> int:
        return sum(bool(re.search(pattern, line)) for line in list(self.out))

    def wait_for(self, pattern: str, stream: str = "out", timeout: float = WAIT_S) -> re.Match:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            m = self.saw(pattern, stream)
            if m:
                return m
            if self.proc.poll() is not None:
                time.sleep(0.2)  # the last lines may still be on their way
                m = self.saw(pattern, stream)
                if m:
                    return m
                pytest.fail(f"{' '.join(self.args[:2])} ended ({self.proc.returncode}) before {pattern!r}:\n"
                            f"{self.text()}")
            time.sleep(0.02)
        pytest.fail(f"timed out waiting for {pattern!r} from {' '.join(self.args[:2])}:\n{self.text()}")

    def text(self) -> str:
        return "".join(self.out[-40:]) + "\n--- stderr ---\n" + "".join(self.err[-40:])

    def finish(self, timeout: float = WAIT_S) -> int:
        try:
            return self.proc.wait(timeout=timeout)
        finally:
            self.stop()

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for t in self._threads:
            t.join(5)
        self._save()

    def _save(self) -> None:
        """With ARMSIGHT_E2E_LOGS set (a folder), every line the process printed goes there: a failure's whole
        story, where the assertion's message holds only the last lines."""
        folder = os.environ.get("ARMSIGHT_E2E_LOGS")
        if not folder:
            return
        os.makedirs(folder, exist_ok=True)
        # (an argument may be a path: its slashes would name folders that are not there)
        name = re.sub(r"[^\w.=-]+", "_", "-".join(self.args[:2]))
        stem = os.path.join(folder, f"{name}-{self.proc.pid}")
        for ext, buf in (("out", self.out), ("err", self.err)):
            with open(f"{stem}.{ext}", "w") as f:
                f.writelines(buf)
        with open(f"{stem}.log", "w") as f:  # both streams in order, each line with the wall time it came
            f.writelines(f"{time.strftime('%H:%M:%S', time.localtime(t))}.{int(t % 1 * 1000):03d} {name} {line}"
                         for t, name, line in sorted(self._timed, key=lambda e: e[0]))


class Router:
    def __init__(self) -> None:
        self.port = free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self.proc: Proc | None = None
        self.start()

    def start(self) -> None:
        self.proc = Proc("router", "--listen", self.endpoint)
        self.proc.wait_for("listening on tcp/127.0.0.1:", timeout=60)

    def restart(self) -> None:
        self.proc.stop()
        self.start()


@pytest.fixture
def router():
    r = Router()
    yield r
    r.proc.stop()


def bringup(router: Router, seed: int = 0, *extra: str) -> Proc:
    p = Proc("bringup", "--sim", "--seed", str(seed), "--transport", "zenoh", "--connect", router.endpoint, *extra)
    p.wait_for("waiting for apps", timeout=WAIT_S)
    return p


def remote_app(router: Router, *extra: str) -> Proc:
    return Proc("run", "color_sorting", "--robot", "remote", "--transport", "zenoh", "--connect", router.endpoint,
                "--json", *extra)


def cli(router: Router, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", CLI, *args, "--connect", router.endpoint], capture_output=True,
                          text=True, timeout=timeout)


def events(app: Proc, name: str) -> list[dict]:
    out = []
    for line in list(app.out):
        if line.startswith("{") and f'"event": "{name}"' in line:
            out.append(json.loads(line))
    return out


def test_a_remote_app_sorts_9_of_9_pauses_resumes_and_rides_out_a_router_restart(router, tmp_path):
    world = bringup(router, 0, "--verbose")  # INFO too: the guard's word when the app leaves
    try:
        # The camera, seen from another process like ros2 topic hz sees it (a few reports, then the last), on
        # the simulator's /clock: the wall clock's rate is the machine's load, not the camera's.
        hz = Proc("topic", "hz", "/depth_cam/rgb/image_raw", "--use-sim-time", "--connect", router.endpoint)
        try:
            deadline = time.monotonic() + WAIT_S
            while hz.count(r"average rate: ") < 4:
                assert time.monotonic() < deadline and hz.proc.poll() is None, hz.text()
                time.sleep(0.1)
        finally:
            hz.stop()
        rates = [float(m) for line in hz.out for m in re.findall(r"average rate: ([0-9.]+)", line)]
        assert 27.0 <= rates[-1] <= 33.0, hz.text()  # about the camera's 30 Hz

        app = remote_app(router, "--out", str(tmp_path / "out"))
        try:
            app.wait_for(r'"event": "placed"')
            off = cli(router, "service", "call", "/color_sorting/enable_sorting", "std_srvs/srv/SetBool",
                      "{data: false}")
            assert off.returncode == 0 and "success: true" in off.stdout, off.stdout + off.stderr
            # A pick under way when the call came may finish; after that nothing new starts.
            time.sleep(3)
            started = len(events(app, "pick"))
            time.sleep(4)
            assert len(events(app, "pick")) == started, app.text()

            router.restart()  # the peers keep their direct link; the CLI reaches them through the new router
            on = cli(router, "service", "call", "/color_sorting/enable_sorting", "std_srvs/srv/SetBool",
                     "{data: true}")
            assert on.returncode == 0 and "success: true" in on.stdout, on.stdout + on.stderr
            app.wait_for(r'"summary"', timeout=WAIT_S)
            assert app.finish() == 0, app.text()
        finally:
            app.stop()
        # Nothing made bringup stop the arm: not the pause, not the router's restart, and not the app's leaving
        # once it was done (the arm idle): that the guard tells as the app having left.
        world.wait_for(r"the app commanding the arm left \(/color_sorting.*\); the arm was idle", "err", timeout=60)
        assert not world.saw(r"arm stopped at t=", "err"), world.text()
        summary = json.loads((tmp_path / "out" / "summary.json").read_text())
        assert summary["placed"] == 9 and summary["blocks"] == 9, summary
        assert len(events(app, "pick")) > started
        assert world.proc.poll() is None  # bringup is still there for the next app
    finally:
        world.stop()


def clock_follower(router: Router):
    """A session in this test reading /clock and the servo states, as a ROS 2 tool would."""
    session = ZenohSession(SessionSettings.from_flags(connect=[router.endpoint], listen=["tcp/127.0.0.1:0"]),
                           domain_id=0)
    node = session.create_node("test_watch")
    clock = node.create_subscription("/clock", "rosgraph_msgs/msg/Clock", type_hash("rosgraph_msgs/msg/Clock"),
                                     IMAGE_QOS)
    states = node.create_subscription(
        "/controller_manager/servo_states", "servo_controller_msgs/msg/ServoStateList",
        type_hash("servo_controller_msgs/msg/ServoStateList"), QoSProfile(durability=Durability.TRANSIENT_LOCAL,
                                                                           depth=1))
    return session, clock, states


def latest(sub, type_name: str):
    last = None
    while (got := sub.take()) is not None:
        last = got
    return None if last is None else deserialize(last.payload, type_name)


def test_killing_the_app_mid_move_stops_the_arm_and_bringup_takes_the_next_app(router, tmp_path):
    world = bringup(router, seed=1)
    session, clock, states = clock_follower(router)
    try:
        app = remote_app(router)
        try:
            app.wait_for(r'"event": "pick"')  # the arm is on its way to the first block
            time.sleep(0.3)
            t = latest(clock, "rosgraph_msgs/msg/Clock")
            assert t is not None
            app.proc.kill()
            killed_at = t.clock.sec + t.clock.nanosec * 1e-9
            stop = world.wait_for(r"arm stopped at t=([0-9.]+): the app commanding the arm went away", "err",
                                  timeout=60)
            assert float(stop.group(1)) - killed_at <= 2.5, world.text()
        finally:
            app.stop()
        # Stopped means still: two states a second of wall time apart read the same pulses, give or take the
        # servos settling where they were stopped (a moving arm covers tens of pulses in that second).
        time.sleep(0.5)
        deadline = time.monotonic() + 30
        while (first := latest(states, "servo_controller_msgs/msg/ServoStateList")) is None:
            assert time.monotonic() < deadline
            time.sleep(0.05)
        time.sleep(1.0)
        second = latest(states, "servo_controller_msgs/msg/ServoStateList")
        assert second is not None
        moved = [abs(a.position - b.position) for a, b in zip(first.servo_state, second.servo_state, strict=True)]
        assert max(moved) <= 3, (first, second)

        # Bringup took the next app; then bringup itself is killed: the app says so and ends, nothing hangs.
        nxt = remote_app(router, "--duration", "60", "--out", str(tmp_path / "next"))
        try:
            nxt.wait_for(r'"event": "pick"')
            assert world.proc.poll() is None
            world.proc.kill()
            rc = nxt.finish(timeout=120)
        finally:
            nxt.stop()
        assert rc == 2, nxt.text()
        assert nxt.saw(r"armsight: error: the world's nodes went away \(/controller_manager", "err"), nxt.text()
        summary = json.loads((tmp_path / "next" / "summary.json").read_text())
        assert summary["ended"].startswith("error: the world's nodes went away"), summary
    finally:
        session.close()
        world.stop()
