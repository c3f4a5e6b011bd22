"""``armsight run ... --robot ros2`` against a stand-in for the vendor's ROS 2 driver nodes, each in its own process.

The stand-in (``tests/support/jetarm_drivers.py``) plays the JetArm's camera driver and servo controller over
rmw_zenoh with the simulated workcell as the arm; it knows nothing of armsight's bringup or graph. The router
runs in the test's process on 127.0.0.1 at a free port; everything listens on loopback only. Conditions are
waited for with generous timeouts; nothing is timed.
"""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from armsight.config.catalogue import default_catalogue
from armsight.transport.zenoh.router import ZenohRouter

pytestmark = pytest.mark.e2e

ROOT = Path(__file__).resolve().parents[2]
DRIVERS = ROOT / "tests" / "support" / "jetarm_drivers.py"
WAIT_S = 90.0


class Process:
    """A child process whose stdout lines are read as they come."""

    def __init__(self, argv: list[str], stdin: bool = False) -> None:
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE if stdin else subprocess.DEVNULL,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     env=dict(os.environ, PYTHONUNBUFFERED="1"))
        self.lines: queue.Queue = queue.Queue()
        self.seen: list[str] = []
        self.out: list[str] = []
        self.err: list[str] = []  # read as it comes too: a child that fills the pipe would block
        self._threads = [threading.Thread(target=self._read, daemon=True),
                         threading.Thread(target=self._read_err, daemon=True)]
        for t in self._threads:
            t.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.out.append(line)
            self.lines.put(line.rstrip("\n"))
        self.lines.put(None)

    def _read_err(self) -> None:
        for line in self.proc.stderr:
            self.err.append(line)

    def stderr(self) -> str:
        """What the process printed on stderr; all of it once it has ended."""
        if self.proc.poll() is not None:
            self._threads[1].join(5)
        return "".join(self.err)

    def _save(self) -> None:
        """With ARMSIGHT_E2E_LOGS set (a folder), every line the process printed goes there."""
        folder = os.environ.get("ARMSIGHT_E2E_LOGS")
        if not folder:
            return
        os.makedirs(folder, exist_ok=True)
        name = Path(str(self.proc.args[2 if self.proc.args[1] == "-m" else 1])).stem
        stem = os.path.join(folder, f"{name}-{self.proc.pid}")
        for t in self._threads:
            t.join(5)
        for ext, buf in (("out", self.out), ("err", self.err)):
            with open(f"{stem}.{ext}", "w") as f:
                f.writelines(buf)

    def wait_line(self, starts: str) -> str:
        while True:
            line = self.lines.get(timeout=WAIT_S)
            if line is None:
                raise AssertionError(f"ended before printing {starts!r}: {self.seen} {self.stderr()}")
            self.seen.append(line)
            if line.startswith(starts):
                return line

    def end(self) -> tuple[int, str]:
        """Wait for the process to end; its exit status and stderr."""
        try:
            self.proc.wait(timeout=WAIT_S)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise AssertionError(f"{self.proc.args} did not end: it hung") from None
        self._save()
        return self.proc.returncode, self.stderr()

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
            self._save()


class Drivers(Process):
    def __init__(self, endpoint: str, labels: str, *extra: str) -> None:
        # 15 frames a second: enough for the app, and half the rendering on a loaded machine
        super().__init__([sys.executable, str(DRIVERS), endpoint, "--labels", labels, "--fps", "15", *extra],
                         stdin=True)
        assert self.wait_line("ready") == "ready"

    def send(self, command: str) -> None:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def truth(self) -> dict:
        """Ends the stand-in (its stdin closes) and returns where the simulated blocks are."""
        self.proc.stdin.close()
        line = self.wait_line("truth ")
        self.end()
        return json.loads(line.removeprefix("truth "))


def run_app(endpoint: str, out: Path, *extra: str) -> Process:
    return Process([sys.executable, "-m", "armsight", "run", "color_sorting", "--robot", "ros2",
                    "--camera", "ros2:/depth_cam/rgb/image_raw", "--connect", endpoint, "--listen",
                    "tcp/127.0.0.1:0", "--out", str(out), "--duration", "120", "--stable-frames", "2", *extra])


@pytest.fixture
def router():
    routers = [ZenohRouter(["tcp/127.0.0.1:0"])]
    (locator,) = routers[0].locators()
    assert locator.startswith("tcp/127.0.0.1:")

    def restart() -> None:
        routers[0].close()
        routers[0] = ZenohRouter([locator])

    yield locator, restart
    routers[0].close()


def test_an_app_picks_a_block_through_the_vendor_drivers_and_a_router_restart(router, tmp_path):
    endpoint, restart = router
    drivers = Drivers(endpoint, "red")
    app = run_app(endpoint, tmp_path)
    try:
        app.wait_line("block 1 of 1: red at")
        restart()  # while the arm picks: the peers' direct link carries on
        app.wait_line("done: 1 placed")
        status, err = app.end()
    finally:
        app.kill()
        truth = drivers.truth()
    assert status == 0, err
    assert "lost the Zenoh router; the drivers are still reached directly" in err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["placed"] == 1 and summary["ended"] == "done" and summary["arm_stopped"] is True
    # The block really moved, in the simulator the drivers own: it stands on the red place position.
    (block,) = truth["blocks"]
    px, py, pz = default_catalogue().place_positions["red"]
    assert abs(block["position"][0] - px) < 0.02 and abs(block["position"][1] - py) < 0.02
    assert abs(block["position"][2] - pz) < 0.005
    assert truth["init_calls"] >= 1 and truth["moves"] > 0


def test_a_killed_driver_ends_the_run_in_one_line_and_nothing_more_is_commanded(router, tmp_path):
    # The servo controller in a process of its own, as on the JetArm, killed while the camera goes on. Killed
    # with the camera in one process that renders, the process took 3-14 s of a machine at load 23 to unmap
    # its memory before its sockets closed (nobody can tell it is gone before), while the app, seeing no
    # image for 3 s when it looked, rightly ended the run on the camera instead.
    endpoint, _ = router
    drivers = Drivers(endpoint, "red,green", "--controller-process")
    (pid,) = [int(ln.split()[-1]) for ln in drivers.seen if ln.startswith("controller pid ")]
    app = run_app(endpoint, tmp_path)
    try:
        app.wait_line("block 1 of 2:")
        os.kill(pid, signal.SIGKILL)
        status, err = app.end()
    finally:
        app.kill()
        truth = drivers.truth()
    assert status == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    said = [ln for ln in lines if "servo controller went away" in ln]
    assert len(said) == 1 and said[0].startswith("armsight: error:"), lines
    assert not any("Traceback" in ln for ln in lines), err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["ended"].startswith("error: the vendor's servo controller went away")
    assert truth["moves"] > 0 and truth["images"] > 0


def test_images_that_stop_let_a_pick_finish_and_end_the_run_when_the_app_looks_again(router, tmp_path):
    endpoint, _ = router
    drivers = Drivers(endpoint, "red,green")
    app = run_app(endpoint, tmp_path)
    try:
        app.wait_line("block 1 of 2:")
        drivers.send("images off")  # while the arm picks, with no need of a frame
        app.wait_line("block 1 of 2: ")
        status, err = app.end()
    finally:
        app.kill()
        truth = drivers.truth()
    assert status == 2, err
    assert any(ln.endswith("placed") for ln in app.seen), app.seen
    # The camera stopping is said, then the run's end when the app looked again; a loaded machine may have
    # starved the drivers' camera for a moment before (said, and then back), which is not what ends the run.
    said = [ln for ln in err.splitlines() if "/depth_cam/rgb/image_raw" in ln and ("stopped" in ln or "back" in ln)]
    assert [ln for ln in said if ln.startswith("armsight: error:")] == said[-1:], err
    assert said[-2].startswith("armsight: warning: nothing on /depth_cam/rgb/image_raw for "), err
    assert said[-1].startswith("armsight: error: the app needs a frame and nothing came on "
                               "/depth_cam/rgb/image_raw"), err
    assert all(ln.startswith("armsight: warning: nothing on") == (i % 2 == 0) for i, ln in enumerate(said[:-2])), err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["ended"].startswith("error: the app needs a frame") and summary["arm_stopped"] is True
    assert summary["placed"] == 1 and truth["moves"] > 0


def test_a_ros2_arm_with_a_local_camera_is_refused_before_anything_opens(tmp_path):
    run = subprocess.run([sys.executable, "-m", "armsight", "run", "color_sorting", "--robot", "ros2", "--camera",
                          "usb:0", "--out", str(tmp_path)], capture_output=True, text=True, timeout=WAIT_S)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines() == [
        "armsight: error: key --camera: --robot ros2 takes its images from a ROS 2 topic: give --camera "
        "ros2:TOPIC or no --camera (got 'usb:0')"]
