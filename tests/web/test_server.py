"""The dashboard's HTTP API and WebSockets against a graph spun in a thread of its own (as a run's executor
is), through FastAPI's TestClient."""

from __future__ import annotations

import threading

import cv2
import numpy as np
import pytest

pytest.importorskip("fastapi")
pytest.importorskip("httpx")

from fastapi.testclient import TestClient  # noqa: E402
from starlette.websockets import WebSocketDisconnect  # noqa: E402

from armsight.config.lab_config import load_lab_config  # noqa: E402
from armsight.errors import ConfigError  # noqa: E402
from armsight.graph import Graph, ManualClock  # noqa: E402
from armsight.graph.messages import Image, SetBool, SetStringList, String, Trigger, image_from_array  # noqa: E402
from armsight.web.bridge import GraphBridge  # noqa: E402
from armsight.web.server import create_app  # noqa: E402


class Spinner:
    """A toy app on a graph, and a thread spinning the graph (the run's executor)."""

    def __init__(self, **bridge_options) -> None:
        self.graph = Graph(ManualClock())
        node = self.graph.create_node("toy")
        self.node = node
        self.events: list[dict] = []
        self.events_total = 0
        self.enabled = True
        self.targets: list[str] = []
        self.triggered = 0
        self.image_pub = node.create_publisher(Image, "/cam/image")
        self.text_pub = node.create_publisher(String, "/toy/status")
        node.create_service(Trigger, "/toy/start", self._start)
        node.create_service(SetBool, "/toy/enable", self._enable)
        node.create_service(SetStringList, "/toy/set_target", self._set_target)
        node.create_timer(0.05, self._tick)
        self.frame = 0
        self.lab_used = None
        self.bridge = GraphBridge(self.graph, self, labels=("red", "green"), **bridge_options)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def get_name(self) -> str:
        return "toy"

    def use_lab_config(self, lab) -> bool:
        self.lab_used = lab
        return True

    def _tick(self) -> None:
        self.frame += 1
        img = np.zeros((48, 64, 3), np.uint8)
        img[:, : self.frame % 64] = (0, 0, 255)
        self.image_pub.publish(image_from_array(img, "bgr8", self.graph.clock.now()))
        self.text_pub.publish(String(data=f"frame {self.frame}"))
        if self.frame % 5 == 0:
            self.events.append({"t": self.graph.clock.now(), "app": "toy", "event": "tick", "n": self.frame})
            self.events_total += 1
            self.node.get_logger().warn(f"tick {self.frame}")

    def _start(self, req, res):
        self.triggered += 1
        res.success, res.message = True, "started"
        return res

    def _enable(self, req, res):
        self.enabled = req.data
        res.success = True
        return res

    def _set_target(self, req, res):
        self.targets = list(req.data)
        res.success = True
        return res

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.graph.run(until=self.graph.clock.now() + 0.05)
            self._stop.wait(0.01)

    def close(self) -> None:
        self._stop.set()
        self.thread.join(5)
        self.graph.close()


@pytest.fixture
def toy():
    t = Spinner()
    yield t
    t.close()


def client(toy: Spinner, token: str | None = None) -> TestClient:
    return TestClient(create_app(toy.bridge, token))


def test_page_favicon_and_static_files(toy):
    c = client(toy)
    page = c.get("/")
    assert page.status_code == 200 and "/static/app.js" in page.text
    assert c.get("/favicon.ico").headers["content-type"].startswith("image/svg")
    assert "WebSocket" in c.get("/static/app.js").text
    assert c.get("/static/../server.py").status_code == 404


def test_graph_lists_nodes_topics_services_and_labels(toy):
    g = client(toy).get("/api/graph").json()
    assert {"toy", "dashboard"} <= set(g["nodes"])
    assert {"name": "/cam/image", "type": "sensor_msgs/msg/Image"} in g["topics"]
    assert {s["name"]: s["type"] for s in g["services"]}["/toy/enable"] == "std_srvs/srv/SetBool"
    assert g["labels"] == ["red", "green"]
    assert g["features"] == {"lab_config": False, "sim": False}  # the page asks for neither


def test_topic_latest_message_as_json_but_not_images(toy):
    c = client(toy)
    r = c.get("/api/topics/toy/status")
    assert r.status_code == 200
    body = r.json()
    assert body["type"] == "std_msgs/msg/String" and body["message"]["data"].startswith("frame ")
    assert c.get("/api/topics/cam/image").status_code == 400
    assert c.get("/api/topics/no/such").status_code == 404


def test_services_called_with_json_and_bad_requests_refused(toy):
    c = client(toy)
    r = c.post("/api/services/toy/start", json={})
    assert r.status_code == 200 and r.json()["response"] == {"success": True, "message": "started"}
    assert toy.triggered == 1
    assert c.post("/api/services/toy/enable", json={"data": False}).status_code == 200
    assert toy.enabled is False
    bad = c.post("/api/services/toy/enable", json={"data": "no"})
    assert bad.status_code == 400 and "true or false" in bad.json()["detail"]
    unknown = c.post("/api/services/toy/enable", json={"dta": True})
    assert unknown.status_code == 400 and "dta" in unknown.json()["detail"]
    assert toy.enabled is False  # nothing changed
    assert c.post("/api/services/toy/set_target", json={"data": ["red"]}).status_code == 200
    assert toy.targets == ["red"]
    assert c.post("/api/services/toy/set_target", json={"data": "red"}).status_code == 400
    assert c.post("/api/services/toy/nope", json={}).status_code == 404


def test_image_websocket_sends_jpeg_frames(toy):
    with client(toy).websocket_connect("/ws/image?topic=/cam/image") as ws:
        stamps = []
        for _ in range(3):
            data = ws.receive_bytes()
            img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
            assert img.shape == (48, 64, 3)
            stamps.append(int((img[:, :, 2] > 128).any(axis=0).sum()))
        assert len(set(stamps)) > 1  # new frames, not one frame resent


def test_state_stream_carries_events_and_logs(toy):
    with client(toy).websocket_connect("/ws/state") as ws:
        events, logs = [], []
        for _ in range(40):
            snap = ws.receive_json()
            events += snap["events"]
            logs += snap["logs"]
            if events and logs:
                break
        assert snap["app"]["name"] == "toy"
        assert events and events[0]["event"] == "tick"
        assert logs and logs[0]["level"] == "WARN" and logs[0]["message"].startswith("tick")
        ns = [e["n"] for e in events]
        assert ns == sorted(set(ns))  # each event once, in order


def test_a_wrong_token_is_refused_everywhere(toy, caplog):
    c = client(toy, token="s3cret")
    assert c.get("/api/graph").status_code == 401
    assert c.get("/api/graph?token=wrong").status_code == 401
    assert c.get("/", headers={"X-Armsight-Token": "wrong"}).status_code == 401
    assert c.post("/api/services/toy/start", json={}).status_code == 401
    assert toy.triggered == 0
    assert c.get("/api/graph?token=s3cret").status_code == 200
    assert c.get("/api/graph", headers={"Authorization": "Bearer s3cret"}).status_code == 200
    with pytest.raises(WebSocketDisconnect):
        with c.websocket_connect("/ws/state?token=wrong") as ws:
            ws.receive_json()
    with c.websocket_connect("/ws/state?token=s3cret") as ws:
        assert "arm" in ws.receive_json()
    assert any("refused" in r.message for r in caplog.records)


def test_the_page_opened_with_the_token_carries_it_in_a_cookie(toy):
    c = client(toy, token="s3cret")
    assert c.get("/?token=s3cret").status_code == 200
    assert c.get("/static/app.js").status_code == 200  # the cookie, no query
    assert c.get("/favicon.ico").status_code == 200
    with c.websocket_connect("/ws/state") as ws:
        assert "arm" in ws.receive_json()
    c.cookies.set("armsight_token", "wrong")
    assert c.get("/api/graph").status_code == 401


class SimRecorder:
    """What the run's SimControl is asked, and its answers (a refusal is a ConfigError, as the real one's)."""

    def __init__(self) -> None:
        self.paused = False
        self.seed = 0

    def status(self):
        return {"paused": self.paused, "seed": self.seed}

    def pause(self, on):
        self.paused = on
        return self.status()

    def new_scene(self, seed):
        if not isinstance(seed, int):
            raise ConfigError("a seed is an integer", key="seed", value=seed)
        self.seed = seed
        return self.status()

    def set_path(self, kind, speed, radius):
        raise ConfigError("this run has no moving target", key="path", value=kind)


@pytest.fixture
def tuned(tmp_path):
    path = tmp_path / "lab_config.yaml"
    t = Spinner(lab=load_lab_config(), lab_path=path, sim=SimRecorder())
    yield t, path
    t.close()


def test_lab_config_read_sampled_saved_and_used_by_the_app_at_once(tuned):
    toy, path = tuned
    c = client(toy)
    got = c.get("/api/lab_config").json()
    assert got["path"] == str(path) and got["colors"]["red"] == {"min": [9, 146, 146], "max": [160, 187, 207]}
    bad = c.put("/api/lab_config", json={"colors": {"red": {"min": [9, 146, 146.5], "max": [160, 187, 207]}}})
    assert bad.status_code == 400 and "integers" in bad.json()["detail"] and str(path) in bad.json()["detail"]
    assert not path.exists() and toy.lab_used is None  # nothing written, nothing changed
    sample = c.post("/api/lab_config/sample", json={"topic": "/cam/image", "box": [0, 0, 4, 48]})
    assert sample.status_code == 200 and sample.json()["pixels"] == 192
    ok = c.put("/api/lab_config", json={"colors": {"red": {"min": sample.json()["min"], "max": sample.json()["max"]}}})
    assert ok.status_code == 200 and ok.json()["applied"] is True and ok.json()["backup"] is None
    assert toy.lab_used["red"].lower == tuple(sample.json()["min"])
    assert load_lab_config(path)["red"].upper == tuple(sample.json()["max"])
    again = c.put("/api/lab_config", json={"colors": {"green": {"min": [0, 0, 0], "max": [255, 255, 255]}}})
    assert again.json()["backup"] == str(path) + ".bak" and (path.parent / "lab_config.yaml.bak").exists()


def test_the_mask_socket_follows_the_range_the_client_sends(tuned):
    toy, _ = tuned
    with client(toy).websocket_connect("/ws/mask?topic=/cam/image") as ws:
        ws.send_json({"min": [0, 0, 0], "max": [255, 255, 255]})  # everything passes
        everything = cv2.imdecode(np.frombuffer(ws.receive_bytes(), np.uint8), cv2.IMREAD_GRAYSCALE)
        ws.send_json({"min": [0, 0, 0], "max": [255, 255, 0]})  # b <= 0: nothing in this image
        for _ in range(10):
            nothing = cv2.imdecode(np.frombuffer(ws.receive_bytes(), np.uint8), cv2.IMREAD_GRAYSCALE)
            if nothing.mean() < 5:
                break
        assert everything.shape == (48, 64) and everything.mean() > 250 and nothing.mean() < 5
        ws.send_json({"min": [200, 0, 0], "max": [100, 255, 255]})
        for _ in range(10):
            msg = ws.receive()
            if msg.get("text"):
                assert "min exceeds max" in msg["text"]
                break
        else:
            raise AssertionError("a range the format cannot hold got no reason")


def test_sim_controls_and_their_refusals(tuned):
    toy, _ = tuned
    c = client(toy)
    assert c.post("/api/sim/pause").json()["paused"] is True
    assert c.get("/api/sim").json()["paused"] is True
    assert c.post("/api/sim/resume").json()["paused"] is False
    assert c.post("/api/sim/scene", json={"seed": 4}).json()["seed"] == 4
    assert c.post("/api/sim/scene", json={"seed": "x"}).status_code == 400
    assert c.post("/api/sim/scene", json={"sed": 4}).status_code == 400
    refused = c.post("/api/sim/path", json={"path": "circle"})
    assert refused.status_code == 400 and "no moving target" in refused.json()["detail"]
    with c.websocket_connect("/ws/state") as ws:
        assert ws.receive_json()["sim"] == {"paused": False, "seed": 4}


def test_without_the_simulator_or_thresholds_those_endpoints_say_so(toy):
    c = client(toy)
    assert c.get("/api/sim").status_code == 404
    assert c.get("/api/lab_config").status_code == 404


def test_image_frames_can_carry_their_stamps(toy):
    with client(toy).websocket_connect("/ws/image?topic=/cam/image&stamps=1") as ws:
        head = ws.receive_json()
        assert cv2.imdecode(np.frombuffer(ws.receive_bytes(), np.uint8), cv2.IMREAD_COLOR).shape == (48, 64, 3)
        assert head["stamp"] >= 0 and head["published"] > 1e9  # the sim clock's stamp, the wall clock's time
