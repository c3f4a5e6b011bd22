import pytest

from armsight.eval.sorting import evaluate
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")

pytestmark = pytest.mark.e2e


def test_eval_reports_every_figure_and_is_deterministic():
    # A short budget: the point is the shape of the answer and the repeatability, not the score.
    out = evaluate(seeds=1, duration=9.0, profile=JETARM)
    assert set(out) == {"scenes", "blocks", "placed_correctly", "success_rate", "sim_seconds_per_block_median",
                        "knocked_out", "deterministic"}
    assert out["scenes"] == 1 and out["blocks"] == 9
    assert 1 <= out["placed_correctly"] <= 2 and out["knocked_out"] == 0
    assert out["deterministic"] is True
    assert 0 < out["sim_seconds_per_block_median"] < 9.0
