"""However a simulated run ends, the arm stops and summary.json and the video are complete (issue 15
items 1-3): SIGTERM and Ctrl-C mid-sort, a duration that runs out mid-task."""

import json
import re
import signal
import time

import pytest

from armsight.cli.main import main
from tests.cli.test_main_signals import STOP_DELAYS, Command, video_frames, wait_until


@pytest.mark.parametrize("signum,rc,ended", [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")])
def test_a_signal_mid_sort_leaves_the_blocks_placed_so_far_and_a_whole_video(signum, rc, ended, tmp_path):
    out = tmp_path / "out"
    cmd = Command("run", "color_sorting", "--json", "--out", str(out), "--video", str(out / "video.mp4"),
                  "--duration", "120")
    assert wait_until(lambda: cmd.saw('"event": "placed"'), timeout=600), cmd.finish(1)
    sent = time.time()
    cmd.proc.send_signal(signum)
    code, err = cmd.finish(timeout=120)
    assert code == rc, err
    assert "Traceback" not in err
    placed_lines = sum('"event": "placed"' in line for line in cmd.lines)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ended"] == ended and summary["arm_stopped"] is True
    assert summary["placed"] == placed_lines >= 1
    assert summary["seed"] == 0 and summary["options"]["app"] == "color_sorting"
    assert video_frames(out / "video.mp4") == summary["video_frames"] > 0
    stopped = re.search(rf"{ended}: the arm was stopped \d+\.\d+ s after the signal \(wall time (\d+\.\d+)\)", err)
    assert stopped, err
    delay = float(stopped.group(1)) - sent
    STOP_DELAYS.append((f"sim {signal.Signals(signum).name}", delay))
    print(f"sim arm stopped {delay:.4f} s after {signal.Signals(signum).name}")


def test_a_duration_that_runs_out_mid_task_warns_and_exits_3(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["run", "path_planning", "--target", "0.15,0.05,0.05,80", "--duration", "2.2", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 3
    assert "warning: the run's 2.2 s ran out while path_planning was still at work (task path_planning.plan" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ended"] == "duration" and summary["unfinished"]["tasks"] == ["path_planning.plan"]
    assert summary["arm_stopped"] is True


def test_a_move_cut_short_by_the_duration_is_said_so(tmp_path, capsys):
    # 1.0 s home move and 0.1 s settle, then the base's move: the end falls inside it.
    code = main(["run", "path_planning", "--target", "0.15,0.05,0.05,80", "--duration", "1.15",
                 "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 3
    assert re.search(r"its last move \(servos 1, sent \d\.\d+ s before the end\) had \d\.\d\d s to go: the arm "
                     r"was stopped where it was", err), err
    cut = json.loads((tmp_path / "summary.json").read_text())["unfinished"]["move_cut_short"]
    assert cut["remaining"] > 0 and cut["targets"][0][0] == 1


def test_a_run_that_finishes_exits_0_and_an_app_that_runs_until_the_duration_too(tmp_path):
    assert main(["run", "path_planning", "--target", "0.15,0.05,0.05,80", "--out", str(tmp_path / "a")]) == 0
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["ended"] == "done"
    assert main(["run", "camera_view", "--duration", "1.6", "--out", str(tmp_path / "b")]) == 0
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["ended"] == "duration"
