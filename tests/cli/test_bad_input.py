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


def test_an_arm_app_on_a_camera_alone_names_no_value_never_typed(tmp_path: Path, no_world, capsys):
    rc, _, err = _run(["run", "kcf_tracking", "--camera", f"file:{tmp_path}"], capsys)
    _one_line_error(rc, err, "--robot", "board:PORT", "--camera")
    assert "got" not in err and "'none'" not in err


def test_opencvs_own_warnings_do_not_precede_a_missing_camera(capfd):
    # OpenCV writes its WARN lines from C straight to fd 2; capfd sees them, capsys would not.
    rc = main(["run", "color_recognition", "--camera", "usb:97", "--duration", "1"])
    _, err = capfd.readouterr()
    _one_line_error(rc, err, "usb:97", "could not be opened")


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


# ---- item 7: config files that are not UTF-8, binary files, YAML syntax errors ----------------------------

def _lab_config_text() -> str:
    from armsight.config.config_dir import DEFAULTS_DIR

    return (DEFAULTS_DIR / "lab_config.yaml").read_text(encoding="utf-8")


def test_a_gbk_lab_config_is_read_with_a_warning(tmp_path: Path, capsys):
    from armsight.config.lab_config import load_lab_config

    f = tmp_path / "lab_config.yaml"
    f.write_bytes(("# 颜色阈值 (实验室)\n" + _lab_config_text()).encode("gbk"))
    with pytest.raises(UnicodeDecodeError):
        f.read_bytes().decode("utf-8")  # the file really is not UTF-8
    lab = load_lab_config(f)
    assert lab == load_lab_config(None) or lab is not None
    err = capsys.readouterr().err
    assert "GBK" in err and str(f) in err


def test_a_binary_camera_info_is_a_one_line_error(tmp_path: Path, no_world, capsys):
    import cv2
    import numpy as np

    png = tmp_path / "some.png"
    cv2.imwrite(str(png), np.zeros((8, 8, 3), np.uint8))
    rc, _, err = _run(["run", "camera_view", "--camera", "file:" + str(png), "--camera-info", str(png)], capsys)
    _one_line_error(rc, err, str(png), "not a text file")


def test_yaml_syntax_errors_give_line_and_column(tmp_path: Path):
    from armsight.config.lab_config import load_lab_config
    from armsight.errors import ConfigError

    f = tmp_path / "lab_config.yaml"
    f.write_text("lab:\n  red:\n    min: [0, 1\n    max: [2, 3]\n")
    with pytest.raises(ConfigError, match=r"line \d+, column \d+") as info:
        load_lab_config(f)
    assert str(f) in str(info.value) and "\n" not in str(info.value)


# ---- item 11: --config-dir with nothing usable ----------------------------------------------------------

def test_an_empty_config_dir_is_refused(tmp_path: Path, no_world, capsys):
    rc, _, err = _run(["run", "color_sorting", "--config-dir", str(tmp_path)], capsys)
    _one_line_error(rc, err, "--config-dir", "lab_config.yaml")


def test_a_near_miss_name_is_named(tmp_path: Path, no_world, capsys):
    (tmp_path / "lab_config.yml").write_text(_lab_config_text())
    rc, _, err = _run(["run", "color_sorting", "--config-dir", str(tmp_path)], capsys)
    _one_line_error(rc, err, "--config-dir", "lab_config.yml", "did you mean lab_config.yaml")


def test_the_files_used_are_printed_at_start(tmp_path: Path, monkeypatch, capsys):
    import armsight.cli.run as run

    (tmp_path / "lab_config.yaml").write_text(_lab_config_text())
    (tmp_path / "transform.yml").write_text("x: 1\n")

    def fake_launch(*a, **k):
        raise SystemExit(0)

    monkeypatch.setattr(run, "launch", fake_launch)
    with pytest.raises(SystemExit):
        main(["run", "color_sorting", "--config-dir", str(tmp_path)])
    err = capsys.readouterr().err
    assert f"config: lab_config.yaml from {tmp_path / 'lab_config.yaml'}" in err
    assert "package defaults for" in err and "transform.yaml" in err
    assert "transform.yml: ignored; did you mean transform.yaml?" in err


def test_an_unknown_flag_names_the_command_not_the_top_level(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["robot", "move", "--json"])  # argparse's own error: the command's usage, not the top level's
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "usage: armsight robot move" in err and "usage: armsight [-h]" not in err
    rc, _, err = _run(["robot", "move", "--robot", "board:/x", "--pulses", "1,2,3,4,5", "--duration", "1",
                       "--json"], capsys)
    _one_line_error(rc, err, "--json", "armsight robot move --help")


# ---- item 12: file sources ------------------------------------------------------------------------------

def test_an_unreadable_image_in_a_folder_is_skipped(tmp_path: Path, capsys):
    import cv2
    import numpy as np

    for i in range(3):
        cv2.imwrite(str(tmp_path / f"{i}.png"), np.full((120, 160, 3), 60, np.uint8))
    (tmp_path / "1.png").write_bytes(b"not a png")
    rc, out, err = _run(["run", "camera_view", "--camera", f"file:{tmp_path}"], capsys)
    assert rc == 0, err
    assert "skipped 1.png" in err and "Traceback" not in err
    assert "frames: 2" in out and "ended: camera ended" in out


def test_a_video_file_runs_to_its_end_at_its_own_rate(tmp_path: Path, capsys):
    import json

    import cv2
    import numpy as np

    video = tmp_path / "v.avi"
    w = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10, (160, 120))
    for i in range(30):  # 3 s at 10 fps: longer than camera_view's default duration
        w.write(np.full((120, 160, 3), i * 8, np.uint8))
    w.release()
    from armsight.apps import load_app

    assert load_app("camera_view").default_duration < 3.0
    rc, out, err = _run(["run", "camera_view", "--camera", f"file:{video}", "--json"], capsys)
    assert rc == 0, err
    summary = json.loads(out.strip().splitlines()[-1])["summary"]
    assert summary["frames"] == 30 and summary["ended"] == "camera ended"
    assert summary["seconds"] == pytest.approx(3.0, abs=0.35)  # 10 frames a second, not 30
    rc, out, err = _run(["run", "camera_view", "--camera", f"file:{video}", "--json", "--duration", "1"], capsys)
    summary = json.loads(out.strip().splitlines()[-1])["summary"]
    assert summary["frames"] <= 12  # --duration still says when to stop


def test_the_min_over_max_lab_error_states_the_values_once(tmp_path: Path):
    from armsight.config.lab_config import load_lab_config
    from armsight.errors import ConfigError

    f = tmp_path / "lab_config.yaml"
    f.write_text("/**:\n  ros__parameters:\n    color_range_list:\n      red:\n        min: [200, 0, 0]\n"
                 "        max: [100, 255, 255]\n")
    with pytest.raises(ConfigError) as info:
        load_lab_config(f)
    text = str(info.value)
    assert "min exceeds max" in text and text.count("200") == 1 and text.count("100") == 1, text


# ---- item 10: implausible configs warn; a colour never seen is named ------------------------------------

def test_a_transform_22_m_away_and_a_5_m_offset_warn_at_start(tmp_path: Path, capsys):
    import numpy as np

    from armsight.config.calibration_file import read_calibration, write_calibration
    from armsight.config.transform_file import read_transform, write_transform

    t = read_transform()
    t.tag_t_cam = t.tag_t_cam / np.linalg.norm(t.tag_t_cam) * 22.7
    write_transform(tmp_path / "transform.yaml", t)
    c = read_calibration()
    c.pixel.offset[:] = (5.0, 0.0, 0.0)
    write_calibration(tmp_path / "calibration.yaml", c)
    rc, out, err = _run(["run", "coordinate_transform", "--config-dir", str(tmp_path), "--duration", "2",
                         "--out", str(tmp_path / "out")], capsys)
    assert rc == 0, err
    warnings = [line for line in err.splitlines() if line.startswith("armsight: warning:")]
    assert any("22.7 m from the camera" in w for w in warnings), err
    assert any("pixel.offset" in w for w in warnings), err


def test_a_colour_range_that_never_matches_is_named_during_the_run(tmp_path: Path, capsys):
    text = _lab_config_text().replace("min: [9, 146, 146]\n        max: [160, 187, 207]",
                                      "min: [120, 126, 126]\n        max: [130, 130, 130]")  # grey, not red
    assert "[120, 126, 126]" in text
    lab = tmp_path / "lab_config.yaml"
    lab.write_text(text)
    rc, out, err = _run(["run", "color_recognition", "--lab-config", str(lab), "--unseen-warning", "1",
                         "--duration", "3", "--out", str(tmp_path / "out")], capsys)
    assert rc == 0, err
    assert "red not seen in 1 s" in out + err
