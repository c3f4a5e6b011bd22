"""The calibration workflow on one realistic simulated arm: each stage's file, and the arm better for it."""

from __future__ import annotations

import numpy as np
import pytest

from armsight.calibration.workflow import STAGE_FILE, STAGES, observe_blocks, run_workflow
from armsight.config.servo_offsets_file import read_servo_offsets
from armsight.robot.profile_registry import get_profile
from armsight.sim.scenario import ScenarioConfig

JETARM = get_profile("jetarm")


@pytest.fixture(scope="module")
def stages(tmp_path_factory):
    from armsight.config.lab_config import default_lab_config_path

    out = tmp_path_factory.mktemp("arm5")
    # The colours are the rooms', not the arm's: the vendor's file stands in (calibrate colors is tested apart).
    return run_workflow(JETARM, "realistic", 5, out, colors=default_lab_config_path())


def test_every_stage_leaves_its_file_and_keeps_the_ones_before(stages):
    assert [s.name for s in stages] == list(STAGES)
    assert stages[0].files == {}
    for before, s in zip(stages, stages[1:], strict=False):
        assert set(s.files) == set(before.files) | {STAGE_FILE[s.name]}
        assert s.files[STAGE_FILE[s.name]].is_file()
    final = stages[-1].world_files()
    assert final["camera_info"].endswith("camera_info.yaml") and final["servo_offsets"].name == "servo_offsets.yaml"


def test_the_stages_recover_the_drawn_arm(stages):
    from armsight.sim.realism import ErrorModel

    by = {s.name: s.summary for s in stages}
    assert by["intrinsics"]["sim_truth"]["ray_err_px_median"] < 1.5
    assert by["servos"]["sim_truth"]["median_abs_error_pulses"] < 2.0
    assert by["extrinsics"]["sim_truth"]["camera_position_err_mm"] < 3.0
    drawn = ErrorModel.draw("realistic", 5).robot.servo_offsets
    dev = read_servo_offsets(stages[-1].files["servo_offsets.yaml"])
    assert all(abs(dev[s] + drawn[s]) <= 2 for s in (1, 2, 3, 4))  # the deviation undoes the offset


def test_localisation_on_a_fresh_layout_of_the_same_arm_improves(stages):
    scenario = ScenarioConfig(seed=7001, blocks=6, overview_camera=False, realism="realistic", arm_seed=5)

    def err(files):
        from armsight.calibration.offsets import match_nearest

        found, truth = observe_blocks(JETARM, scenario, files)
        m = np.array([p for _, p in found]).reshape(-1, 3)
        t = np.array([b.position for b in truth]).reshape(-1, 3)
        pairs = match_nearest(m, t, 0.03)
        return np.median([np.linalg.norm(m[i, :2] - t[j, :2]) for i, j in pairs]) * 1000

    before, after = err(stages[0].files), err(stages[-1].files)
    assert after < 2.5 < before
