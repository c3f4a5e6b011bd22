"""Every app of the course runs headless in the simulator for a short simulated time and writes its outputs."""

import json

import cv2
import pytest

from armsight.cli.main import main
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")

WINDOWS = {
    "camera_view": ["BGR"],
    "color_space": ["BGR", "lab_image", "hsv_image", "color_space"],
    "color_threshold": ["BGR", "lab_image", "mask", "result_image"],
    "color_recognition": ["BGR", "result_image"],
    "pixel_coordinate": ["BGR", "result_image"],
    "object_pose": ["BGR", "result_image"],
    "perspective": ["BGR", "perspective"],
    "coordinate_transform": ["BGR", "result_image"],
}


@pytest.mark.parametrize("app", sorted(WINDOWS))
def test_vision_app_writes_its_windows(app, tmp_path, capsys):
    assert main(["run", app, "--duration", "1.6", "--out", str(tmp_path)]) == 0
    for window in WINDOWS[app]:
        img = cv2.imread(str(tmp_path / f"{window}.png"))
        assert img is not None and img.size > 0, window
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["frames"] > 0 and summary["app"] == app


def test_object_pose_prints_json_lines_with_positions(tmp_path, capsys):
    assert main(["run", "object_pose", "--duration", "1.6", "--json"]) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    poses = [rec for rec in lines if "x" in rec]
    assert {p["label"] for p in poses} >= {"red", "green", "blue"}
    # Every block of the default scene lies in the work area.
    assert all(0.09 < p["x"] < 0.24 and -0.08 < p["y"] < 0.1 for p in poses)
    assert lines[-1]["summary"]["app"] == "object_pose"


def test_path_planning_turns_the_base_first_then_the_arm_then_lowers(tmp_path, capsys):
    assert main(["run", "path_planning", "--target", "0.15,0.05,0.04,80", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["steps"] == ["base", "arm", "lower"] and summary["ended"] == "done"
    assert summary["pitch"] == 80 and summary["pitch_used"] == 80
    reached = summary["reached_pulses"]
    from armsight.robot.kinematics import forward_kinematics_pulses

    pos = forward_kinematics_pulses(reached, profile=JETARM).position
    assert abs(pos[0] - 0.15) < 0.01 and abs(pos[1] - 0.05) < 0.01 and abs(pos[2] - 0.04) < 0.01


def test_path_planning_reports_the_pitch_the_search_used(tmp_path):
    # Straight down is out of reach this far out; the search settles on a shallower pitch and says so.
    assert main(["run", "path_planning", "--target", "0.3,0,0.03,90", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["ended"] == "done" and summary["pitch"] == 90 and summary["pitch_used"] < 90


def test_positioning_clamp_picks_one_stable_block(tmp_path):
    assert main(["run", "positioning_clamp", "--color", "green", "--duration", "12", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["placed"] == 1 and summary["results"][0]["label"] == "green"
    assert (tmp_path / "result_image.png").exists()
