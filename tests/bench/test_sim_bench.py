"""armsight bench sim: the figures it prints (measured there, never asserted as timings here)."""

import json
import os
import subprocess
import sys


def test_bench_sim_prints_its_figures():
    from armsight.bench.sim import run
    from armsight.robot.profile_registry import get_profile

    result = run(seconds=0.5, profile=get_profile("jetarm"))
    for key in ("physics_steps_per_s", "render_ms_median", "realtime_factor_with_camera"):
        assert isinstance(result[key], float) and result[key] > 0


def _bench(*flags: str) -> dict:
    # Its own process: --threads sets the rasteriser's thread count (read once per process) and the CPU affinity.
    res = subprocess.run([sys.executable, "-m", "armsight", "bench", "sim", "--seconds", "0.2", "--json", *flags],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def test_threads_default_to_the_cpus_a_run_gets_and_one_pins_a_core():
    cpus = len(os.sched_getaffinity(0))
    assert _bench()["threads"] == cpus
    one = _bench("--threads", "1")
    assert one["threads"] == 1 and one["frames"] == 6 and one["realtime_factor_with_camera"] > 0


def test_threads_must_be_positive():
    res = subprocess.run([sys.executable, "-m", "armsight", "bench", "sim", "--threads", "0"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "threads" in res.stderr and len(res.stderr.strip().splitlines()) == 1
