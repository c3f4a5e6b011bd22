"""The calibration commands' world: refusals in one line before anything opens (the world's own waits for
--robot ros2 are bringup.init_finish_wait's, tested there)."""

from __future__ import annotations

import pytest

from armsight.cli.main import main


@pytest.mark.parametrize("command", ["servos", "hand-eye", "extrinsics", "offsets"])
@pytest.mark.parametrize("robot, words", [("remote", ("--robot", "ros2")), ("none", ("--robot", "moves the arm"))])
def test_a_world_calibration_cannot_drive_is_refused_before_it_opens(command, robot, words, capsys, monkeypatch):
    import armsight.cli._calibration_world as calibration_world

    monkeypatch.setattr(calibration_world, "open_world", lambda *a, **k: pytest.fail("a world was opened"))
    extra = ["--known", "0.1,0.0"] if command == "offsets" else []
    rc = main(["calibrate", command, "--robot", robot, *extra])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("armsight: error: "), err
    for word in words:
        assert word in lines[0], err
