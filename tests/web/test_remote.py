"""``armsight dashboard --transport zenoh``: a dashboard in a process of its own, attached over a Zenoh router on
127.0.0.1 to a simulated run in another, serves that run's topics, frames and services."""

from __future__ import annotations

import asyncio
import json
import signal
import subprocess
import sys
import time
import urllib.error
import urllib.request

import pytest

from armsight.web.bench import dashboard_url

pytest.importorskip("fastapi")
pytest.importorskip("zenoh")
websockets = pytest.importorskip("websockets")

pytestmark = pytest.mark.e2e
WAIT_S = 120.0


def _get(url: str, body: dict | None = None) -> tuple[int, dict]:
    req = urllib.request.Request(url, data=None if body is None else json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"}, method="GET" if body is None else "POST")
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"{}")


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_a_dashboard_attaches_to_a_run_elsewhere():
    from armsight.transport.zenoh.router import ZenohRouter

    with ZenohRouter(["tcp/127.0.0.1:0"]) as router:
        (loc,) = router.locators()
        run = subprocess.Popen([sys.executable, "-m", "armsight", "run", "camera_view", "--sim", "--duration", "900",
                                "--transport", "zenoh", "--connect", loc],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        dash = subprocess.Popen([sys.executable, "-m", "armsight", "dashboard", "--transport", "zenoh",
                                 "--connect", loc, "--port", "0"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True)
        try:
            deadline = time.monotonic() + WAIT_S
            url = dashboard_url(dash, WAIT_S)
            assert url, "the dashboard did not print its address"
            while True:
                status, graph = _get(f"{url}/api/graph")
                names = {t["name"]: t["type"] for t in graph.get("topics", [])}
                services = {s["name"]: s["type"] for s in graph.get("services", [])}
                if "/depth_cam/rgb/image_raw" in names and "/kinematics/set_pose_target" in services:
                    break
                assert time.monotonic() < deadline, f"the run's graph never showed: {graph}"
                time.sleep(0.5)
            assert names["/controller_manager/joint_states"] == "sensor_msgs/msg/JointState"
            status, joints = _get(f"{url}/api/topics/controller_manager/joint_states")
            assert status == 200 and len(joints["message"]["name"]) >= 5

            async def two_frames() -> list[bytes]:
                ws_url = url.replace("http://", "ws://") + "/ws/image?topic=/depth_cam/rgb/image_raw"
                async with websockets.connect(ws_url, max_size=1 << 22) as ws:
                    return [await asyncio.wait_for(ws.recv(), WAIT_S) for _ in range(2)]

            frames = asyncio.run(two_frames())
            assert all(f[:2] == b"\xff\xd8" for f in frames)  # JPEG
            status, answer = _get(f"{url}/api/services/kinematics/set_pose_target",
                                  {"position": [0.15, 0.0, 0.05], "pitch": 80.0, "pitch_range": [-90.0, 90.0],
                                   "resolution": 1.0})
            assert status == 200, answer
            assert answer["response"]["success"] is True and len(answer["response"]["pulse"]) == 5
        finally:
            _stop(dash)
            _stop(run)
    assert dash.returncode in (0, 143)
