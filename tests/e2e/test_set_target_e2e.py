"""``armsight service call /color_sorting/set_target`` steers a running sort from another process (issue 12): the
sort runs under the simulator with ``--transport zenoh`` (its own process), the call comes from another, both on
a router at 127.0.0.1 (a free port). After the call only red blocks are picked, and the sort ends when no red is
left, leaving the others on the table."""

from __future__ import annotations

import json

import pytest

from tests.e2e.test_split_deployment_e2e import WAIT_S, Proc, Router, cli, events

pytestmark = pytest.mark.e2e


def test_set_target_narrows_a_running_sort_to_red(tmp_path):
    router = Router()
    try:
        app = Proc("run", "color_sorting", "--transport", "zenoh", "--connect", router.endpoint, "--json",
                   "--duration", "120", "--out", str(tmp_path / "out"))
        try:
            app.wait_for(r'"event": "pick"', timeout=WAIT_S)
            call = cli(router, "service", "call", "/color_sorting/set_target", "armsight_msgs/srv/SetStringList",
                       "{data: [red]}")
            assert call.returncode == 0 and "success: true" in call.stdout, call.stdout + call.stderr
            app.wait_for(r'"event": "targets"', timeout=WAIT_S)
            app.wait_for(r'"summary"', timeout=WAIT_S)
            assert app.finish() == 0, app.text()
        finally:
            app.stop()
    finally:
        router.proc.stop()
    # From the app's own word of the change (the CLI's return may come several picks later on a loaded machine):
    # a pick chosen just before it may be reported just after it; every later one is red.
    (changed,) = events(app, "targets")
    assert changed["targets"] == ["red"]
    after = [p for p in events(app, "pick") if p["t"] >= changed["t"]]
    reds = [p for p in after if p["label"] == "red"]
    assert reds and all(p["label"] == "red" for p in after[1:]), after
    first_red = reds[0]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["targets"] == ["red"] and summary["ended"] == "done"
    (done,) = events(app, "done")
    assert done["left"] == []  # no target (red) left on the table
    assert summary["placed"] < 9  # the scene's other blocks stayed where they were
    placed_after = [r for r in summary["results"] if r["result"] == "placed" and r["t"] > first_red["t"]]
    assert placed_after and all(r["label"] == "red" for r in placed_after)
