"""armsight sim snapshot and armsight sim move."""

from __future__ import annotations

import json

import cv2
import numpy as np

from armsight.cli.main import main
from armsight.robot.kinematics import forward_kinematics_pulses
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")


def test_snapshot_writes_the_scene_and_repeats_for_a_seed(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["sim", "snapshot", "--seed", "7", "--blocks", "4", "--out", str(a)]) == 0
    assert main(["sim", "snapshot", "--seed", "7", "--blocks", "4", "--out", str(b)]) == 0
    scene = json.loads((a / "scene.json").read_text())
    assert len(scene["blocks"]) == 4
    for blk in scene["blocks"]:
        assert set(blk) >= {"label", "position", "yaw_deg"} and len(blk["position"]) == 3
    assert np.array(scene["camera"]["K"]).shape == (3, 3)
    assert np.array(scene["camera"]["T_world_cam"]).shape == (4, 4)
    assert (a / "scene.json").read_bytes() == (b / "scene.json").read_bytes()
    for name in ("wrist.png", "overview.png"):
        ia, ib = cv2.imread(str(a / name)), cv2.imread(str(b / name))
        assert ia.shape == (480, 640, 3) and np.array_equal(ia, ib)
    c = tmp_path / "c"
    assert main(["sim", "snapshot", "--seed", "8", "--blocks", "4", "--out", str(c)]) == 0
    assert (c / "scene.json").read_bytes() != (a / "scene.json").read_bytes()


def test_move_reports_the_pulses_read_back_and_the_tool(tmp_path, capsys):
    capsys.readouterr()
    argv = ["sim", "move", "--pulses", "500,520,210,50,500", "--gripper", "200", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    for got, want in zip(out["pulses"], [500, 520, 210, 50, 500], strict=True):
        assert abs(got - want) <= 2
    assert abs(out["gripper"] - 200) <= 2
    fk = forward_kinematics_pulses([500, 520, 210, 50, 500], profile=JETARM).position
    assert np.linalg.norm(np.array(out["tool_position"]) - fk) < 0.002
    assert (tmp_path / "wrist.png").exists() and (tmp_path / "scene.json").exists()


def test_bad_pulses_are_a_one_line_error(capsys):
    assert main(["sim", "move", "--pulses", "500,520", "--json"]) == 2
    err = capsys.readouterr().err
    assert "--pulses" in err and len(err.strip().splitlines()) == 1
