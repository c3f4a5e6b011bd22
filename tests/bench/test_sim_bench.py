"""armsight bench sim: the figures it prints (measured there, never asserted as timings here)."""


def test_bench_sim_prints_its_figures():
    from armsight.bench.sim import run
    from armsight.robot.profile_registry import get_profile

    result = run(seconds=0.5, profile=get_profile("jetarm"))
    for key in ("physics_steps_per_s", "render_ms_median", "realtime_factor_with_camera"):
        assert isinstance(result[key], float) and result[key] > 0
