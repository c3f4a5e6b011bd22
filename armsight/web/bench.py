"""the dashboard in headless Chromium: frames per second, frame latency, the server's CPU per frame

``armsight bench dashboard`` starts ``armsight run camera_view --sim --dashboard`` (real-time pace, the wrist
camera's 640x480 frames at 30 fps of the sim clock), opens the page in Debian's Chromium (Playwright, walled
off from the network as the browser tests are) and, after a warm-up, counts over ``--seconds`` of wall time:

- ``browser_fps``: frames the page received per wall-clock second;
- ``frame_latency_ms_p50`` (and ``_p95``): from a frame's publication by the camera node (its camera stamp,
  which under real-time pace is the wall clock's moment of the render; the server sends it beside the frame)
  to the page's receipt of the JPEG, both on this machine's wall clock;
- ``server_cpu_ms_per_frame``: CPU time of the dashboard's threads in the run's process (the server's event
  loop and its JPEG encoders, read from ``/proc``) per frame sent;
- ``sim_realtime_factor``: sim seconds per wall second over the same window (below 1: the simulator itself
  could not keep up) and ``camera_fps``, the frames the camera published per wall second: the most the
  browser could have got.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from armsight.bringup.nodes import CAMERA_FPS
from armsight.errors import ConfigError
from armsight.figures import print_figures
from armsight.validate import positive

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--proxy-server=http://127.0.0.1:9",
                 "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost, EXCLUDE 127.0.0.1"]
SERVER_THREADS = ("armsight-web",)  # the server's event loop and its encoders (armsight.web.server.THREAD_NAME)
START_TIMEOUT_S = 180.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seconds", type=positive(), default=10.0, help="wall seconds measured (default 10)")
    parser.add_argument("--warmup", type=positive(), default=3.0, help="wall seconds before measuring (default 3)")
    parser.add_argument("--app", default="camera_view", help="the app the run serves (default camera_view)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")


def _server_cpu_s(pid: int) -> float:
    """CPU seconds (user + system) of the run's dashboard threads so far."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            comm = (task / "comm").read_text().strip()
            if not comm.startswith(SERVER_THREADS):
                continue
            fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:  # the thread ended meanwhile
            continue
        total += int(fields[11]) + int(fields[12])  # utime, stime (fields 14 and 15 of stat)
    return total / tick


def chromium_pids(marker: str) -> list[int]:
    """Chromium's processes whose command line holds ``marker`` (its profile folder): Playwright's browser is
    not in our process group, so it is ended by PID."""
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / "cmdline").read_bytes().decode(errors="replace")
            except OSError:
                continue
            if marker in cmd and "chrom" in cmd:
                pids.append(int(d.name))
    return pids


def _percentile(xs: list[float], q: float) -> float | None:
    if not xs:
        return None
    v = sorted(xs)
    return round(v[min(len(v) - 1, int(q * len(v)))], 1)


def dashboard_url(proc: subprocess.Popen, timeout_s: float) -> str | None:
    """The base URL a dashboard process prints on stderr ("dashboard at http://..."), without a trailing
    slash or query; None when it ends or ``timeout_s`` passes first."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = proc.stderr.readline() if proc.stderr is not None else ""
        if not line:
            return None
        if m := re.search(r"dashboard at (http://[^?\s]+)", line):
            return m.group(1).rstrip("/")
    return None


def _start_run(app: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([sys.executable, "-m", "armsight", "run", app, "--sim", "--duration", "3600",
                             "--dashboard", "--port", "0"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)
    url = dashboard_url(proc, START_TIMEOUT_S)
    if url is not None:
        return proc, url
    _stop(proc)
    raise ConfigError("the dashboard run did not start", key="--app", value=app)


def _stop(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(60)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def measure(seconds: float, warmup: float = 3.0, app: str = "camera_view") -> dict[str, Any]:
    if not Path(CHROMIUM).exists():
        raise ConfigError("Debian's chromium is not installed (apt-get install chromium)", file=CHROMIUM)
    os.environ["PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD"] = "1"
    from playwright.sync_api import sync_playwright

    proc, url = _start_run(app)
    profile = tempfile.mkdtemp(prefix="armsight-bench-chromium-")
    pw = sync_playwright().start()
    try:
        context = pw.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, headless=True,
                                                        args=CHROMIUM_ARGS, viewport={"width": 1280, "height": 900})
        try:
            page = context.new_page()
            page.goto(url, wait_until="load", timeout=START_TIMEOUT_S * 1000)
            page.wait_for_function("() => window.armsight && window.armsight.framesReceived() > 3",
                                   timeout=START_TIMEOUT_S * 1000)
            page.wait_for_timeout(warmup * 1000)
            size = page.evaluate("[document.querySelector('#frame').naturalWidth, "
                                 "document.querySelector('#frame').naturalHeight]")
            f0, t0 = page.evaluate("[window.armsight.framesReceived(), window.armsight.simTime()]")
            cpu0, w0 = _server_cpu_s(proc.pid), time.monotonic()
            page.wait_for_timeout(seconds * 1000)
            f1, t1, lat = page.evaluate("[window.armsight.framesReceived(), window.armsight.simTime(), "
                                        "window.armsight.latencies()]")
            cpu1, w1 = _server_cpu_s(proc.pid), time.monotonic()
        finally:
            pids = chromium_pids(profile)
            try:
                context.close()
            finally:
                for pid in pids:  # not in our process group: by PID
                    try:
                        os.kill(pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
    finally:
        pw.stop()
        _stop(proc)
    frames = f1 - f0
    lat = lat[-frames:] if frames > 0 else []
    wall = w1 - w0
    return {"app": app, "image": size, "seconds": round(wall, 2), "frames": frames,
            "browser_fps": round(frames / wall, 1),
            "frame_latency_ms_p50": _percentile(lat, 0.5), "frame_latency_ms_p95": _percentile(lat, 0.95),
            "server_cpu_ms_per_frame": round((cpu1 - cpu0) * 1000 / frames, 2) if frames else None,
            "sim_realtime_factor": round((t1 - t0) / wall, 3) if t0 is not None and t1 is not None else None,
            # what the camera published per wall second: the most the browser could get
            "camera_fps": round((t1 - t0) / wall * CAMERA_FPS, 1) if t0 is not None and t1 is not None else None,
            "cpus": os.cpu_count()}


def main(args: argparse.Namespace) -> int:
    print_figures(measure(args.seconds, args.warmup, args.app), args.json)
    return 0
