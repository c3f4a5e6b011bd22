import json

import numpy as np
import pytest

from armsight.cli.main import main
from armsight.robot.kinematics import forward_kinematics_pulses


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_fk_json_shape(capsys):
    out = _json(capsys, ["robot", "fk", "--pulses", "500,520,210,50,500", "--json"])
    assert set(out) == {"position", "pitch_deg", "roll_deg", "yaw_deg", "T_world_tool"}
    assert np.allclose(out["position"], forward_kinematics_pulses([500, 520, 210, 50, 500]).position)
    assert np.array(out["T_world_tool"]).shape == (4, 4)


def test_ik_json_shape_and_negative_range(capsys):
    out = _json(capsys, ["robot", "ik", "--position", "0.1655,0.009,0.015", "--pitch", "80", "--pitch-range",
                         "-90,90", "--resolution", "1", "--json"])
    assert set(out) == {"reachable", "pulses", "pitch_deg", "reason"}
    assert out["reachable"] and out["pitch_deg"] == 80 and len(out["pulses"]) == 5 and out["reason"] is None
    far = _json(capsys, ["robot", "ik", "--position", "0.6,0,0.1", "--pitch", "80", "--pitch-range", "-90,90",
                         "--json"])
    assert far == {"reachable": False, "pulses": None, "pitch_deg": None, "reason": "out of reach"}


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
