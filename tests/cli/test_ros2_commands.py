"""The ros2-style commands as processes against another process's rmw_zenoh peer, through a router.

The router listens on 127.0.0.1 at a free port, the peer (``ros2_peer.py``) and every command connect to it
there and listen on loopback only. Conditions are waited for with timeouts; nothing is timed.
"""

import json
import os
import queue
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import yaml

from armsight.transport.zenoh.router import ZenohRouter

PEER = Path(__file__).with_name("ros2_peer.py")
WAIT_S = 60.0


class Peer:
    def __init__(self, endpoint: str) -> None:
        self.proc = subprocess.Popen([sys.executable, str(PEER), endpoint], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        first = self.lines.get(timeout=WAIT_S)
        assert first == "ready", self.proc.stderr.read() if first is None else first

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))
        self.lines.put(None)

    def wait_line(self, wanted: str) -> None:
        while (line := self.lines.get(timeout=WAIT_S)) != wanted:
            assert line is not None, f"the peer ended before printing {wanted!r}"

    def close(self) -> None:
        self.proc.stdin.close()  # the peer's way out: its stdin closes
        try:
            self.proc.wait(timeout=WAIT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture(scope="module")
def endpoint():
    with ZenohRouter(["tcp/127.0.0.1:0"]) as router:
        (locator,) = router.locators()
        assert locator.startswith("tcp/127.0.0.1:") and not locator.endswith(":0")
        yield locator


@pytest.fixture(scope="module")
def peer(endpoint):
    p = Peer(endpoint)
    yield p
    p.close()


def armsight(endpoint: str, *argv: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "armsight", *argv, "--connect", endpoint,
                           "--listen", "tcp/127.0.0.1:0"], capture_output=True, text=True, timeout=WAIT_S,
                          env={**os.environ, **(env or {})})


def ok(result: subprocess.CompletedProcess) -> str:
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_topic_list_shows_the_peers_topics_with_types(endpoint, peer):
    lines = ok(armsight(endpoint, "topic", "list", "-t")).splitlines()
    assert "/chatter [std_msgs/msg/String]" in lines
    assert "/camera/image_raw [sensor_msgs/msg/Image]" in lines
    assert "/commands [std_msgs/msg/String]" in lines  # a subscription's topic is listed too, as ros2 does


def test_node_and_service_list(endpoint, peer):
    assert "/talker" in ok(armsight(endpoint, "node", "list")).splitlines()
    assert "/talker/enable [std_srvs/srv/SetBool]" in ok(armsight(endpoint, "service", "list", "-t")).splitlines()


def test_ros_domain_id_is_honoured(endpoint, peer):
    # the peer is in domain 0: from domain 7 there is nothing to see
    assert ok(armsight(endpoint, "topic", "list", env={"ROS_DOMAIN_ID": "7"})) == ""
    assert ok(armsight(endpoint, "topic", "list", env={"ROS_DOMAIN_ID": "0"})) != ""


def test_topic_info_counts_publishers_and_subscriptions(endpoint, peer):
    assert ok(armsight(endpoint, "topic", "info", "/chatter")).splitlines() == [
        "Type: std_msgs/msg/String", "Publisher count: 1", "Subscription count: 0"]
    assert ok(armsight(endpoint, "topic", "info", "/commands")).splitlines() == [
        "Type: std_msgs/msg/String", "Publisher count: 0", "Subscription count: 1"]


def test_topic_echo_prints_yaml_documents(endpoint, peer):
    out = ok(armsight(endpoint, "topic", "echo", "/chatter", "--count", "3"))
    assert out.endswith("---\n") and out.count("---\n") == 3
    docs = [d for d in yaml.safe_load_all(out) if d is not None]
    numbers = [int(d["data"].removeprefix("hello ")) for d in docs]
    assert len(numbers) == 3 and numbers == sorted(numbers) and len(set(numbers)) == 3


def test_topic_echo_summarises_an_image(endpoint, peer):
    out = ok(armsight(endpoint, "topic", "echo", "/camera/image_raw", "sensor_msgs/msg/Image", "--once"))
    (doc,) = [d for d in yaml.safe_load_all(out) if d is not None]
    assert doc["header"] == {"stamp": {"sec": 1, "nanosec": 500_000_000}, "frame_id": "camera_frame"}
    assert (doc["height"], doc["width"], doc["encoding"], doc["step"]) == (480, 640, "bgr8", 1920)
    assert doc["data"] == "<921600 bytes>"


def test_topic_hz_reports_a_rate(endpoint, peer):
    (line,) = ok(armsight(endpoint, "topic", "hz", "/chatter", "--json", "--count", "1")).splitlines()
    report = json.loads(line)
    assert set(report) == {"topic", "average_rate", "min_s", "max_s", "std_dev_s", "window"}
    assert report["topic"] == "/chatter" and report["window"] >= 1
    assert 0 < report["min_s"] <= report["max_s"] and report["average_rate"] > 0


def test_topic_pub_reaches_the_peers_subscription(endpoint, peer):
    out = ok(armsight(endpoint, "topic", "pub", "/commands", "std_msgs/msg/String", "{data: stop now}", "--once"))
    assert "publishing #1: std_msgs.msg.String(data='stop now')" in out
    peer.wait_line("command: stop now")


def test_service_call_prints_the_response(endpoint, peer):
    out = ok(armsight(endpoint, "service", "call", "/talker/enable", "std_srvs/srv/SetBool", "{data: false}"))
    assert "requester: making request: std_srvs.srv.SetBool_Request(data=False)" in out
    response = yaml.safe_load(out.split("response:\n", 1)[1])
    assert response == {"success": True, "message": "enabled is false"}


@pytest.mark.parametrize("argv, words", [
    (("topic", "echo", "/chatter", "std_msgs/msg/Nope", "--once"), ("std_msgs/msg/Nope",)),
    (("service", "call", "/talker/enable", "std_srvs/srv/Nope"), ("std_srvs/srv/Nope",)),
    (("topic", "pub", "/commands", "std_msgs/msg/String", "{dat: 1}"), ("dat",)),
])
def test_bad_input_is_one_line_and_exit_2(endpoint, argv, words):
    result = armsight(endpoint, *argv)
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert all(w in result.stderr for w in words)


def test_an_unreachable_router_is_one_line_and_exit_2():
    with ZenohRouter(["tcp/127.0.0.1:0"]) as router:
        (closed,) = router.locators()  # a port that was free, and is closed again below
    result = armsight(closed, "topic", "list")
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "--connect" in result.stderr and closed in result.stderr


def test_humble_form_has_no_type_hash(endpoint):
    import time

    from armsight.transport.zenoh.config import SessionSettings
    from armsight.transport.zenoh.session import ZenohSession
    from armsight.wire import deserialize, type_hash

    settings = SessionSettings.from_flags(connect=[endpoint], listen=["tcp/127.0.0.1:0"])
    with ZenohSession(settings, distro="humble") as session:
        sub = session.create_node("humble_listener").create_subscription(
            "/humble_chatter", "std_msgs/msg/String", type_hash("std_msgs/msg/String"))
        assert sub.key_expr.endswith("/std_msgs::msg::dds_::String_/TypeHashNotSupported")
        ok(armsight(endpoint, "topic", "pub", "/humble_chatter", "std_msgs/msg/String", "{data: hi}", "--once",
                    "--ros-distro", "humble"))
        deadline = time.monotonic() + WAIT_S
        while (msg := sub.take()) is None:
            assert time.monotonic() < deadline, "the Humble-form sample never arrived"
            time.sleep(0.02)
        assert msg.key_expr == sub.key_expr
        assert deserialize(msg.payload, "std_msgs/msg/String").data == "hi"
