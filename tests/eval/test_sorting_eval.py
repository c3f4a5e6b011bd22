import pytest

from armsight.eval.sorting import evaluate
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")

pytestmark = pytest.mark.e2e


def test_eval_reports_every_figure_and_is_deterministic():
    # A short budget: the point is the shape of the answer and the repeatability, not the score. It ends
    # while the arm looks for the third block (ended mid-carry, the arm would hold a block off the work area).
    out = evaluate(seeds=1, duration=8.0, profile=JETARM)
    assert set(out) == {"scenes", "blocks", "placed_correctly", "success_rate", "sim_seconds_per_block_median",
                        "servo_limit_s_per_block", "knocked_out", "deterministic", "rss_mb_first_scene",
                        "rss_mb_last_scene"}
    assert out["scenes"] == 1 and out["blocks"] == 9
    assert 1 <= out["placed_correctly"] <= 4 and out["knocked_out"] == 0
    assert out["deterministic"] is True
    assert 0 < out["sim_seconds_per_block_median"] < 8.0
    # A lower bound of the measured time, and not nothing: the arm moved.
    assert 0 < out["servo_limit_s_per_block"] < out["sim_seconds_per_block_median"]
    assert out["rss_mb_first_scene"] > 0 and out["rss_mb_last_scene"] > 0


def test_a_scene_is_released_without_the_garbage_collector():
    import gc
    import weakref

    from armsight.eval.sorting import _app_settings, run_scene
    from armsight.sim import workcell

    cells = []
    real_init = workcell.Workcell.__init__

    def init(self, *a, **k):
        real_init(self, *a, **k)
        cells.append(weakref.ref(self))

    spec, settings = _app_settings(JETARM)
    gc.collect()
    gc.disable()
    try:
        workcell.Workcell.__init__ = init
        result = run_scene(0, 2, 2.0, spec, settings, profile=JETARM)
    finally:
        workcell.Workcell.__init__ = real_init
        gc.enable()
    assert result.blocks == 9
    # The workcell (its model, data and renderers) went when the scene ended, with no collector pass.
    assert len(cells) == 1 and cells[0]() is None
