"""``armsight run APP --dashboard``: the token rule, and a simulated run serving its graph while it runs."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
import urllib.error
import urllib.request

import pytest

from armsight.errors import ConfigError
from armsight.web.attach import check_port, dashboard_token

pytest.importorskip("fastapi")


def test_token_needed_off_localhost_only():
    assert dashboard_token("127.0.0.1", None) is None
    assert dashboard_token("127.0.0.1", "given") == "given"
    made = dashboard_token("0.0.0.0", None)
    assert made and len(made) >= 20 and made != dashboard_token("0.0.0.0", None)
    assert dashboard_token("0.0.0.0", "mine") == "mine"
    with pytest.raises(ConfigError):
        dashboard_token("0.0.0.0", " ")
    with pytest.raises(ConfigError):
        check_port(70000)


def _get(url: str, timeout: float = 30.0) -> tuple[int, dict]:
    try:
        with urllib.request.urlopen(url, timeout=timeout) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"{}")


@pytest.mark.e2e
def test_a_sim_run_serves_its_graph_with_a_token():
    proc = subprocess.Popen([sys.executable, "-m", "armsight", "run", "camera_view", "--sim", "--duration", "30",
                             "--dashboard", "--port", "0", "--host", "0.0.0.0"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        url = token = None
        deadline = time.monotonic() + 120
        while (url is None or token is None) and time.monotonic() < deadline:
            line = proc.stderr.readline()
            if not line:
                break
            if m := re.search(r"dashboard at (http://\S+)", line):
                url = m.group(1)
            if m := re.search(r"dashboard token: (\S+)", line):
                token = m.group(1)
        assert url and token, "the run did not print the dashboard's address and token"
        base = re.sub(r"^http://0\.0\.0\.0", "http://127.0.0.1", url.split("?")[0]).rstrip("/")
        assert _get(f"{base}/api/graph")[0] == 401
        status, graph = _get(f"{base}/api/graph?token={token}")
        assert status == 200
        assert {"name": "/depth_cam/rgb/image_raw", "type": "sensor_msgs/msg/Image"} in graph["topics"]
        status, joints = _get(f"{base}/api/topics/controller_manager/joint_states?token={token}")
        assert status == 200 and joints["type"] == "sensor_msgs/msg/JointState"
        # Real-time pace: the sim clock follows the wall clock, so the 30 s run is still going now.
        assert proc.poll() is None
    finally:
        proc.terminate()
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    assert proc.returncode in (0, 143)
