import pytest

from armsight.bringup.world import WorldOptions, open_world
from armsight.robot.profile_registry import get_profile
from armsight.sim.scenario import ScenarioConfig

JETARM = get_profile("jetarm")


def test_sim_world_starts_at_the_observation_pose_with_the_gripper_open():
    world = open_world(WorldOptions(scenario=ScenarioConfig(seed=2, blocks=3, overview_camera=False), profile=JETARM))
    try:
        got = world.bus.read_positions([1, 2, 3, 4, 5, 10])
        for sid, p in zip([1, 2, 3, 4, 5], world.profile.poses.observation, strict=True):
            assert abs(got[sid] - p) <= 2
        assert abs(got[10] - 200) <= 2
        t0 = world.clock.now()
        frame = world.camera.read()
        assert frame.image.shape == (480, 640, 3) and frame.stamp == t0 and frame.seq == 1
        assert (world.camera.last_T_world_cam == world.sim.ground_truth().T_world_cam).all()
        world.clock.sleep(0.5)
        assert world.clock.now() - t0 == pytest.approx(0.5)
        assert world.camera.read().seq == 2
        assert len(world.sim.ground_truth().blocks) == 3
    finally:
        world.close()
