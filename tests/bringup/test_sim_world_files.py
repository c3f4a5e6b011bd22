"""The simulated world takes the files a calibration writes: a camera_info (its frames carry it) and servo
deviations (the bus adds them)."""

from __future__ import annotations

import numpy as np
import pytest

from armsight.bringup.world import WorldOptions, open_world
from armsight.config.camera_info_file import load_camera_info, write_camera_info_file
from armsight.config.servo_offsets_file import write_servo_offsets
from armsight.errors import ConfigError
from armsight.geometry.camera_model import CameraModel
from armsight.robot.profile_registry import get_profile
from armsight.sim.scenario import ScenarioConfig

JETARM = get_profile("jetarm")


def test_a_camera_info_file_is_the_worlds_and_its_frames_camera(tmp_path):
    nominal = load_camera_info()
    K = nominal.K.copy()
    K[0, 0] = 455.5
    path = write_camera_info_file(tmp_path / "camera_info.yaml", CameraModel(K=K, D=np.array([-0.4, 0.1, 0, 0, 0]),
                                                                             width=640, height=480))
    world = open_world(WorldOptions(profile=JETARM, scenario=ScenarioConfig(blocks=1, overview_camera=False),
                                    camera_info=str(path)))
    try:
        frame = world.camera.read()
        assert world.camera_info.fx == pytest.approx(455.5) and frame.info.fx == pytest.approx(455.5)
        assert frame.info.D[0] == pytest.approx(-0.4)
        assert world.sim.K[0, 0] == pytest.approx(450.0)  # the render is the simulator's true camera still
    finally:
        world.close()


def test_a_camera_info_of_another_size_is_refused(tmp_path):
    path = write_camera_info_file(tmp_path / "small.yaml", CameraModel.pinhole(300, 300, 160, 120, 320, 240))
    with pytest.raises(ConfigError, match="640x480"):
        open_world(WorldOptions(profile=JETARM, scenario=ScenarioConfig(blocks=0, overview_camera=False),
                                camera_info=str(path)))


def test_servo_deviations_cancel_the_drawn_zero_offsets(tmp_path):
    scenario = ScenarioConfig(seed=2, blocks=0, overview_camera=False, realism="realistic")
    world = open_world(WorldOptions(profile=JETARM, scenario=scenario))
    try:
        drawn = dict(world.sim.errors.robot.servo_offsets)
    finally:
        world.close()
    path = write_servo_offsets(tmp_path / "servo_offsets.yaml", {s: -o for s, o in drawn.items()})
    world = open_world(WorldOptions(profile=JETARM, scenario=scenario, servo_offsets=path))
    try:
        target = [480, 540, 230, 80, 520]
        world.bus.move(1.0, list(zip(JETARM.arm_servo_ids, target, strict=True)))
        world.clock.sleep(1.5)
        true_pulses = [JETARM.joint(s).pulse(a) for s, a in zip(JETARM.arm_servo_ids, world.sim.joint_angles_deg(),
                                                                  strict=True)]
        # Within the deadband (1 pulse) of where it was told to go, whatever its zero offset.
        assert np.abs(np.asarray(true_pulses) - target).max() <= 1.5
    finally:
        world.close()
