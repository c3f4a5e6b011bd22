"""--realism on the calibrate commands: refused off the simulator and without simulated views, in one line."""

from __future__ import annotations

import json

import pytest

from armsight.cli.main import main


def _one_line_error(capsys, argv, *words):
    rc = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("armsight: error: "), err
    for w in words:
        assert w in lines[0], err


@pytest.mark.parametrize("command", ["servos", "hand-eye", "extrinsics", "offsets"])
def test_realism_is_refused_on_a_real_arm(command, capsys, monkeypatch):
    import armsight.cli._calibration_world as calibration_world

    monkeypatch.setattr(calibration_world, "open_world", lambda *a, **k: pytest.fail("a world was opened"))
    extra = ["--known", "0.1,0.0"] if command == "offsets" else []
    _one_line_error(capsys, ["calibrate", command, "--robot", "board:/dev/null", "--camera", "usb:0",
                             "--realism", "realistic", *extra], "--realism")


def test_intrinsics_realism_needs_rendered_views(tmp_path, capsys):
    _one_line_error(capsys, ["calibrate", "intrinsics", "--images", str(tmp_path), "--realism", "harsh"], "--realism")


def test_a_missing_servo_offsets_file_is_named(tmp_path, capsys):
    _one_line_error(capsys, ["calibrate", "extrinsics", "--servo-offsets", str(tmp_path / "none.yaml")],
                    "--servo-offsets", "none.yaml")


def test_intrinsics_of_a_realistic_camera_reports_its_error(tmp_path, capsys):
    out = tmp_path / "camera_info.yaml"
    rc = main(["calibrate", "intrinsics", "--render-views", "12", "--realism", "realistic", "--seed", "5",
               "--fix-k3", "--out", str(out), "--json"])
    res = json.loads(capsys.readouterr().out)
    assert rc == 0 and out.is_file()
    assert res["sim_K"]["fx"] != 450.0  # the drawn camera's
    assert abs(res["sim_truth"]["cx_err_px"]) < 1.5 and res["sim_truth"]["ray_err_px_median"] < 1.5
