"""The --calibrate path's scoring: per-stage tallies and where a sorted scene's failures come from."""

from __future__ import annotations

import numpy as np
import pytest

from armsight.eval.calibrated import StageTally, sorting_failures
from armsight.eval.sorting import SceneResult


class _Block:
    def __init__(self, label, x, y):
        self.label, self.position = label, np.array([x, y, 0.015])


def test_a_stage_tally_matches_by_label_within_the_gate():
    t = StageTally()
    truth = [_Block("red", 0.10, 0.00), _Block("red", 0.15, 0.00), _Block("blue", 0.20, 0.05)]
    found = [("red", np.array([0.101, 0.0, 0.015])), ("blue", np.array([0.25, 0.05, 0.015])),
             ("green", np.array([0.2, 0.0, 0.015]))]
    t.add(found, truth)
    d = t.as_dict()
    assert d["blocks"] == 1 and d["missed"] == 2 and d["extra"] == 2
    assert d["median_err_mm"] == pytest.approx(1.0)
    t.summaries += [{"rms_px": 0.1, "sim_truth": {"err": 2.0}}, {"rms_px": 0.3, "sim_truth": {"err": 4.0}}]
    d = t.as_dict()
    assert d["calibration_rms_px_median"] == pytest.approx(0.2) and d["calibration_sim_truth.err_median"] == 3.0
    t.summaries += [{"rms_px": 0.2, "applied": True}]
    d = t.as_dict()
    assert d["calibration_applied_fraction"] == pytest.approx(1 / 3, abs=1e-4)  # a yes/no: the share of arms saying yes


def test_failures_split_into_missed_failed_unreachable_and_off():
    events = [{"result": "placed", "label": "red", "from": [0.102, 0.0, 0.015], "t": 5.0},
              {"result": "placed", "label": "blue", "from": [0.2, 0.05, 0.015], "t": 10.0},
              {"result": "skipped", "label": "green", "reason": "slipped 3 times", "t": 20.0},
              {"result": "skipped", "label": "tag1", "reason": "unreachable: too far", "t": 25.0}]
    scene = SceneResult(seed=0, blocks=6, placed_correctly=1, knocked_out=0, per_block_seconds=[], sim_seconds=30.0,
                        final=[], events=events)
    f = sorting_failures(scene, [_Block("red", 0.10, 0.0), _Block("blue", 0.2, 0.05)])
    assert f["missed"] == 2 and f["grasps_failed"] == 1 and f["unreachable"] == 1 and f["placed_off"] == 1
    assert f["pick_err_mm"] == pytest.approx([2.0, 0.0], abs=1e-9)


def test_the_calibrated_bench_camera_needs_an_arm_and_its_files():
    from armsight.bench.vision import run
    from armsight.errors import ConfigError
    from armsight.robot.profile_registry import get_profile

    with pytest.raises(ConfigError, match="--arm-seed"):
        run(1, camera="calibrated", profile=get_profile("jetarm"), realism="realistic")
