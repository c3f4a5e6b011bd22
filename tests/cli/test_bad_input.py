"""Issue 15 items 6-13: bad input is refused in one line (exit 2) before any world opens, never a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from armsight.cli.main import main


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line_error(rc: int, err: str, *words: str) -> None:
    assert rc == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("armsight: error: "), err
    assert "Traceback" not in err
    for w in words:
        assert w in lines[0], err


@pytest.fixture
def no_world(monkeypatch):
    """Any world opened is a failure: the check must come first."""
    def refuse(*a, **k):
        raise AssertionError("a world was opened before the bad flag was refused")

    import armsight.bringup.sim_world as sim_world

    monkeypatch.setattr(sim_world, "open_workcell", refuse)
    import armsight.cli.run as run

    monkeypatch.setattr(run, "launch", refuse)


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    f = tmp_path / "plain_file"
    f.write_text("x")
    return f


# ---- item 6: output paths checked first ------------------------------------------------------------------

@pytest.mark.parametrize("argv, flag", [
    (["run", "color_sorting", "--out", "{file}/sub"], "--out"),
    (["run", "color_space", "--out", "{file}"], "--out"),
    (["run", "color_sorting", "--video", "{file}/v.mp4"], "--video"),
    (["sim", "snapshot", "--out", "{file}"], "--out"),
    (["sim", "snapshot", "--out", "/proc/armsight-test/x"], "--out"),
    (["sim", "move", "--pulses", "500,500,500,500,500", "--out", "{file}/d"], "--out"),
    (["calibrate", "offsets", "--out", "{file}/x.yaml"], "--out"),
    (["calibrate", "extrinsics", "--out", "{file}/x.yaml"], "--out"),
    (["calibrate", "hand-eye", "--out", "{file}/x.yaml"], "--out"),
    (["calibrate", "intrinsics", "--out", "{file}/x.yaml"], "--out"),
    (["bench", "vision", "--annotate", "{file}/a.png"], "--annotate"),
])
def test_output_paths_are_checked_before_the_world_opens(argv, flag, a_file, no_world, capsys):
    argv = [a.replace("{file}", str(a_file)) for a in argv]
    rc, _, err = _run(argv, capsys)
    _one_line_error(rc, err, flag)


def test_output_folder_that_can_be_made_passes_and_nothing_is_left(tmp_path: Path):
    from armsight.validate import output_dir, output_file

    assert output_dir(tmp_path / "a" / "b", "--out") == tmp_path / "a" / "b"
    assert output_file(tmp_path / "c" / "x.yaml", "--out") == tmp_path / "c" / "x.yaml"
    assert output_dir(tmp_path, "--out") == tmp_path
    assert list(tmp_path.iterdir()) == []  # the write probes leave nothing behind


# ---- item 8: numeric flags ------------------------------------------------------------------------------

@pytest.mark.parametrize("argv, flag", [
    (["run", "path_planning", "--duration", "nan"], "--duration"),
    (["run", "path_planning", "--duration", "inf"], "--duration"),
    (["run", "path_planning", "--duration", "0"], "--duration"),
    (["eval", "sorting", "--seeds", "0"], "--seeds"),
    (["eval", "sorting", "--seeds", "-3"], "--seeds"),
    (["eval", "sorting", "--duration", "0"], "--duration"),
    (["robot", "move", "--robot", "board:/nonexistent", "--pulses", "500,500,500,500,500", "--duration", "-1"],
     "--duration"),
    (["robot", "move", "--robot", "board:/nonexistent", "--pulses", "500,500,500,500,500", "--duration", "0"],
     "--duration"),
    (["robot", "move", "--robot", "board:/nonexistent", "--pulses", "500,500,500,500,500", "--duration", "1",
      "--timeout", "-1"], "--timeout"),
    (["robot", "doctor", "--robot", "board:/nonexistent", "--timeout", "-1"], "--timeout"),
    (["sim", "move", "--pulses", "500,500,500,500,500", "--duration", "inf"], "--duration"),
    (["run", "path_planning", "--target", "0.15,0.05,nan,80"], "--target"),
])
def test_numeric_flags_are_refused_in_one_line(argv, flag, no_world, capsys):
    import armsight.eval.sorting as sorting

    rc, _, err = _run(argv, capsys)
    _one_line_error(rc, err, flag)
    assert sorting  # imported: the eval module is the one refusing, before its first scene


def test_number_helper():
    from armsight.errors import ConfigError
    from armsight.validate import Number, check_number

    assert Number(int, lo=1, key="--n")("3") == 3
    assert Number(float, above=0, key="--d")("0.5") == 0.5
    for bad in ("nan", "inf", "-inf", "0", "x"):
        with pytest.raises(ConfigError, match="--d"):
            Number(float, above=0, key="--d")(bad)
    with pytest.raises(ConfigError, match="integer"):
        Number(int, key="--n")("1.5")
    with pytest.raises(ConfigError, match="at most 10"):
        check_number(11, "--x", hi=10)


# ---- item 13: messages and the parser --------------------------------------------------------------------

def test_negative_numbers_need_no_equals_sign(monkeypatch, capsys):
    got = {}
    import armsight.cli.run as run

    def fake_launch(spec, settings, wopts, options, **kw):
        got["settings"] = settings
        raise SystemExit(0)

    monkeypatch.setattr(run, "launch", fake_launch)
    with pytest.raises(SystemExit):
        main(["run", "path_planning", "--target", "-0.15,0,0.05,80"])
    assert got["settings"].target[0] == pytest.approx(-0.15)


def test_run_alone_lists_the_apps(capsys):
    rc, _, err = _run(["run"], capsys)
    assert rc == 2
    assert "color_sorting" in err and "path_planning" in err
    assert "required" not in err


def test_positioning_clamp_blames_color(no_world, capsys):
    rc, _, err = _run(["run", "positioning_clamp", "--color", "purple"], capsys)
    _one_line_error(rc, err, "--color", "purple")
    assert "--targets" not in err


# ---- item 9: ranges refused, not clamped, the same everywhere ---------------------------------------------

def test_a_pitch_out_of_range_is_refused_not_clamped(no_world, capsys):
    rc, _, err = _run(["run", "path_planning", "--target", "0.15,0.05,0.05,200"], capsys)
    _one_line_error(rc, err, "--target", "-90..90")


def test_robot_ik_unreachable_exits_non_zero(capsys):
    assert main(["robot", "ik", "--position", "0.6,0,0.1"]) == 1
    assert "unreachable" in capsys.readouterr().out
    rc, _, err = _run(["robot", "ik", "--position", "0.15,0,0.05", "--pitch", "200"], capsys)
    _one_line_error(rc, err, "--pitch")


@pytest.mark.parametrize("argv", [
    ["sim", "move", "--pulses", "500,500,500,500,500", "--gripper", "900"],
    ["robot", "move", "--robot", "board:/nonexistent", "--pulses", "500,500,500,500,500", "--gripper", "900",
     "--duration", "1"],
])
def test_the_gripper_range_is_the_profiles_everywhere(argv, no_world, capsys):
    from armsight.robot.profile_registry import get_profile

    g = get_profile("jetarm").gripper
    assert (g.pulse_min, g.pulse_max) == (g.open_pulse, g.full_closed_pulse)  # the fingers' travel
    rc, _, err = _run(argv, capsys)
    _one_line_error(rc, err, "--gripper", f"{g.pulse_min}..{g.pulse_max}")
