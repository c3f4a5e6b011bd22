"""``armsight bringup --robot board:PORT --camera file:IMG --transport zenoh`` (issue 12, split deployment on a
real arm): the controller board is the emulator on a pty in this process, bringup a child process, and the
ros2-style commands other processes on a router at 127.0.0.1 (a free port). Bringup serves the vendor's
``init_finish``, publishes the camera and servo states, and turns a ServosPosition on ``/servo_controller``
into one bus-servo frame to the board; its end stops the servos."""

from __future__ import annotations

import time

import cv2
import numpy as np
import pytest
import yaml

from armsight.devices.emulator import BoardEmulator
from armsight.devices.protocol import ServoMove, ServoStop
from armsight.robot.profile_registry import get_profile
from tests.e2e.test_split_deployment_e2e import WAIT_S, Proc, Router, cli

pytestmark = pytest.mark.e2e


def documents(text: str) -> list[dict]:
    return [d for d in yaml.safe_load_all(text) if d is not None]


def test_bringup_serves_the_board_and_camera_to_other_processes(tmp_path):
    img = tmp_path / "table.png"
    picture = np.zeros((480, 640, 3), np.uint8)
    picture[100:200, 300:400] = (0, 0, 200)
    cv2.imwrite(str(img), picture)
    with BoardEmulator(battery_period_s=0.05, profile=get_profile("jetarm")) as emu:
        router = Router()
        world = None
        try:
            world = Proc("bringup", "--robot", f"board:{emu.port}", "--camera", f"file:{img}", "--transport",
                         "zenoh", "--connect", router.endpoint)
            world.wait_for("waiting for apps", timeout=WAIT_S)

            init = cli(router, "service", "call", "/controller_manager/init_finish", "std_srvs/srv/Trigger")
            assert init.returncode == 0 and "success: true" in init.stdout, init.stdout + init.stderr
            states = cli(router, "topic", "echo", "/controller_manager/servo_states", "--once")
            assert states.returncode == 0, states.stderr
            (doc,) = documents(states.stdout)
            pulses = {s["id"]: s["position"] for s in doc["servo_state"]}
            assert pulses[1] == 500 and pulses[10] == 700  # the emulator's servos as they start
            image = cli(router, "topic", "echo", "/depth_cam/rgb/image_raw", "--once")
            assert image.returncode == 0, image.stderr
            (doc,) = documents(image.stdout)
            assert (doc["height"], doc["width"], doc["encoding"]) == (480, 640, "bgr8")

            move = cli(router, "topic", "pub", "/servo_controller", "servo_controller_msgs/msg/ServosPosition",
                       "{duration: 0.5, position_unit: pulse, position: [{id: 1, position: 600}]}", "--once")
            assert move.returncode == 0, move.stdout + move.stderr
            deadline = time.monotonic() + WAIT_S
            while not any(isinstance(c, ServoMove) for c in emu.commands):
                assert time.monotonic() < deadline and world.proc.poll() is None, world.text()
                time.sleep(0.02)
            assert [c for c in emu.commands if isinstance(c, ServoMove)][0] == ServoMove(500, ((1, 600),))
        finally:
            if world is not None:
                world.stop()
            router.proc.stop()
        assert world.proc.returncode is not None
        assert any(isinstance(c, ServoStop) for c in emu.commands)  # bringup's end stopped the arm
