"""A scene written to a folder loads in MuJoCo on its own, home keyframe included."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from armsight.errors import ConfigError
from armsight.robot.kinematics import forward_kinematics_pulses
from armsight.robot.profile_registry import get_profile
from armsight.sim.model.export import SCENE_FILE, export_model, write_model
from armsight.sim.scenario import ScenarioConfig

JETARM = get_profile("jetarm")

OBSERVATION = [500, 520, 210, 50, 500]


@pytest.mark.parametrize("profile", [JETARM, get_profile("jetarm_rail")], ids=["jetarm", "rail"])
def test_written_scene_loads_from_its_folder_with_the_home_keyframe(tmp_path, profile):
    scenario = ScenarioConfig(seed=5, blocks=6, moving_target="tag1", chessboard=True, lens_distortion=True)
    built = export_model(scenario, profile)
    written = write_model(built, tmp_path / "scene")
    assert written[0] == tmp_path / "scene" / SCENE_FILE
    assert {p.name for p in written[1:]} == set(built.assets) and all(p.exists() for p in written)
    m = mujoco.MjModel.from_xml_path(str(written[0]))
    assert m.camera("wrist_wide").id >= 0 and m.body("chessboard").id >= 0 and m.body("carrier").id >= 0
    d = mujoco.MjData(m)
    d.qpos[:] = m.key("home").qpos
    mujoco.mj_forward(m, d)
    fk = forward_kinematics_pulses(OBSERVATION, profile).position
    assert np.linalg.norm(d.site("tool_site").xpos - fk) < 1e-6
    # The gripper is open: each pad half of the open gap off the tool axis.
    assert np.isclose(d.joint("finger_left").qpos[0], 0.03) and np.isclose(d.joint("finger_right").qpos[0], 0.03)


def test_the_written_model_is_the_one_the_simulator_builds():
    from armsight.sim.workcell import Workcell

    scenario = ScenarioConfig(seed=2, blocks=3, shade_variation=True, light_variation=True)
    with Workcell(scenario, JETARM) as cell:
        assert export_model(scenario, JETARM).xml == cell.xml


def test_an_out_path_that_is_a_file_is_refused(tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    with pytest.raises(ConfigError, match="not a folder"):
        write_model(export_model(ScenarioConfig(blocks=0), JETARM), f)
    assert f.read_text() == "x"
