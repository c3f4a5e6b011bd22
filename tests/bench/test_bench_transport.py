"""armsight bench transport: it runs between two processes and prints its figures (measured there, never
asserted as timings here)."""

import json
import subprocess
import sys


def test_bench_transport_prints_its_figures():
    result = subprocess.run([sys.executable, "-m", "armsight", "bench", "transport", "--json", "--images", "20",
                             "--latency-samples", "10", "--rate", "50", "--calls", "10"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout)
    for key in ("image_msgs_per_s", "image_latency_ms_p50", "image_latency_ms_p99", "service_roundtrip_ms_p50",
                "cpu_ms_per_image"):
        assert figures[key] > 0, key
    assert figures["image_latency_ms_p50"] <= figures["image_latency_ms_p99"]
    # A loaded machine may starve the receiver through a 20-frame burst (it then takes only the last, keep
    # last 1): such a burst is sent again, so the rate always comes from two frames or more.
    assert 2 <= figures["image_received"] <= figures["image_sent"] == 20
    assert figures["image_dropped"] == 20 - figures["image_received"]
    assert figures["image_bursts"] >= 1
    assert 1 <= figures["latency_frames_received"] <= 10
    assert figures["service_calls"] == 10
    # one machine, two processes: frames go through the shared-memory pool (those sent back to back while
    # the reader still holds every chunk take the plain copy), at most every frame sent, warm-up included
    assert 1 <= figures["image_sent_shared_memory"] <= 30 + 20 * figures["image_bursts"] + 10


def test_bad_counts_are_one_line_and_exit_2():
    result = subprocess.run([sys.executable, "-m", "armsight", "bench", "transport", "--calls", "0"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "--calls" in result.stderr
