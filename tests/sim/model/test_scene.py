"""The composed scene: parts in one MJCF, the home keyframe at the observation pose."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from armsight.errors import ConfigError
from armsight.robot.kinematics import forward_kinematics_pulses
from armsight.robot.profile_registry import get_profile
from armsight.sim.model.mjcf import ModelPart
from armsight.sim.model.scene import HOME_KEY, compose, scenario_model, scenario_parts
from armsight.sim.scenario import ScenarioConfig, layout_blocks

JETARM = get_profile("jetarm")


def _compile(scenario: ScenarioConfig, profile=JETARM):
    built = scenario_model(scenario, profile, layout_blocks(scenario))
    return mujoco.MjModel.from_xml_string(built.xml, assets=built.assets)


@pytest.mark.parametrize("profile", [JETARM, get_profile("jetarm_rail")], ids=["jetarm", "rail"])
def test_home_keyframe_is_the_observation_pose(profile):
    scenario = ScenarioConfig(seed=3, blocks=5)
    m = _compile(scenario, profile)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(HOME_KEY).id)
    mujoco.mj_forward(m, d)
    fk = forward_kinematics_pulses(profile.poses.observation, profile).position
    assert np.linalg.norm(d.site("tool_site").xpos - fk) < 1e-6
    # Every block starts where the layout put it, and the actuators hold the pose they start in.
    for p in layout_blocks(scenario):
        assert np.allclose(d.body(p.name).xpos, p.position, atol=1e-8)
    mujoco.mj_step(m, d, nstep=50)
    assert np.linalg.norm(d.site("tool_site").xpos - fk) < 5e-4


def test_parts_keep_their_bodies_in_order():
    scenario = ScenarioConfig(seed=1, blocks=4, moving_target="tag2", chessboard=True)
    parts = scenario_parts(scenario, JETARM, layout_blocks(scenario))
    assert [p.name for p in parts] == ["arena", "arm", "objects", "chessboard"]
    m = _compile(scenario)
    names = [m.body(i).name for i in range(m.nbody)]
    blocks = [p.name for p in layout_blocks(scenario)]
    assert names.index("base") < names.index(blocks[0]) < names.index("carrier") < names.index("chessboard")
    assert [m.actuator(i).name for i in range(m.nu)] == [f"a_j{k}" for k in range(1, 6)] + [
        "a_finger_left", "a_finger_right"]
    # The table, the blocks and every geom of the arm collide, nothing else (the carrier, the chessboard, decals).
    colliding = {i for i in range(m.ngeom) if m.geom_contype[i] or m.geom_conaffinity[i]}
    base = m.body("base").id
    arm = {i for i in range(m.ngeom) if m.body_rootid[m.geom_bodyid[i]] == base}
    assert len(arm) >= 12
    assert {m.geom(i).name for i in colliding - arm} == {"table", *blocks}
    assert arm <= colliding


def test_two_parts_cannot_write_different_files_of_one_name():
    a = ModelPart("a", files={"t.png": b"1"})
    b = ModelPart("b", files={"t.png": b"2"})
    with pytest.raises(ConfigError, match="t.png"):
        compose([a, b])
    assert compose([a, ModelPart("c", files={"t.png": b"1"})]).assets == {"t.png": b"1"}
