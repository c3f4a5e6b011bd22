import json

import numpy as np
import pytest

from armsight.cli.main import main
from armsight.robot.kinematics import forward_kinematics_pulses
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")


def _json(capsys, argv, code=0):
    assert main(argv) == code
    return json.loads(capsys.readouterr().out)


def test_fk_json_shape(capsys):
    out = _json(capsys, ["robot", "fk", "--pulses", "500,520,210,50,500", "--json"])
    assert set(out) == {"position", "pitch_deg", "roll_deg", "yaw_deg", "T_world_tool"}
    assert np.allclose(out["position"], forward_kinematics_pulses([500, 520, 210, 50, 500], profile=JETARM).position)
    assert np.array(out["T_world_tool"]).shape == (4, 4)


def test_ik_json_shape_and_negative_range(capsys):
    out = _json(capsys, ["robot", "ik", "--position", "0.1655,0.009,0.015", "--pitch", "80", "--pitch-range",
                         "-90,90", "--resolution", "1", "--json"])
    assert set(out) == {"reachable", "pulses", "pitch_deg", "reason"}
    assert out["reachable"] and out["pitch_deg"] == 80 and len(out["pulses"]) == 5 and out["reason"] is None
    far = _json(capsys, ["robot", "ik", "--position", "0.6,0,0.1", "--pitch", "80", "--pitch-range", "-90,90",
                         "--json"], code=1)
    assert far == {"reachable": False, "pulses": None, "pitch_deg": None, "reason": "out of reach"}


def test_a_target_the_arm_would_collide_at_is_unreachable_with_the_reason(capsys):
    # The tool point inside the base: every pitch of the search folds the arm into it. Exit 1, as for any
    # unreachable target.
    assert main(["robot", "ik", "--position", "0,0,0", "--pitch", "80"]) == 1
    assert "unreachable (the arm would hit its base)" in capsys.readouterr().out
    out = _json(capsys, ["robot", "ik", "--position", "0,0,0", "--pitch", "80", "--json"], code=1)
    assert out == {"reachable": False, "pulses": None, "pitch_deg": None, "reason": "the arm would hit its base"}


def test_human_output_and_bad_input(capsys):
    assert main(["robot", "ik", "--position", "0.15,0,0.02"]) == 0
    assert "pulses" in capsys.readouterr().out
    assert main(["robot", "fk", "--pulses", "500,500,500"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--pulses" in err


@pytest.mark.parametrize("extra", [[], ["--json"]])
def test_workspace_writes_a_png(tmp_path, capsys, extra):
    out = tmp_path / "ws.png"
    assert main(["robot", "workspace", "--out", str(out), "--mm-per-px", "5", *extra]) == 0
    assert out.stat().st_size > 1000
    text = capsys.readouterr().out
    if extra:
        assert json.loads(text)["out"] == str(out)


def test_profile_flag_picks_the_arm(capsys):
    fixed = _json(capsys, ["robot", "fk", "--pulses", "500,520,210,50,500", "--json"])
    rail = _json(capsys, ["robot", "fk", "--pulses", "500,520,210,50,500", "--json", "--profile", "jetarm_rail"])
    assert rail["position"][2] - fixed["position"][2] == pytest.approx(0.06, abs=1e-9)
    assert rail == _json(capsys, ["robot", "fk", "--pulses", "500,520,210,50,500", "--json", "--sliding-rail"])
    assert main(["robot", "fk", "--pulses", "500,520,210,50,500", "--profile", "ur5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--profile" in err and "jetarm, jetarm_rail" in err


@pytest.mark.parametrize("argv", [
    ["run", "path_planning"], ["sim", "snapshot", "--out", "x"], ["sim", "move", "--pulses", "1,2,3,4,5"],
    ["robot", "fk", "--pulses", "1"], ["robot", "ik", "--position", "0,0,0"], ["robot", "workspace"],
    ["robot", "doctor", "--robot", "board:x"], ["robot", "move", "--robot", "b", "--pulses", "1", "--duration", "1"],
    ["geometry", "pixel-to-world", "--pixel", "1,1", "--pulses", "1"],
    ["calibrate", "intrinsics"], ["calibrate", "extrinsics"], ["calibrate", "hand-eye"], ["calibrate", "offsets"],
    ["calibrate", "servos"],
    ["bench", "ik"], ["bench", "sim"], ["bench", "vision"],
    ["eval", "localization"], ["eval", "sorting"], ["eval", "tracking", "--app", "color_tracking"],
])
def test_every_command_that_touches_an_arm_takes_profile(argv):
    from armsight.cli.main import build_parser

    full = [*argv, "--profile", "jetarm_rail"]
    if argv[0] == "run":
        import argparse

        from armsight.cli.run import _common

        parser = argparse.ArgumentParser()
        _common(parser)
        args = parser.parse_args(["--profile", "jetarm_rail"])
    else:
        args = build_parser(full).parse_args(full)
    assert args.profile is get_profile("jetarm_rail")
