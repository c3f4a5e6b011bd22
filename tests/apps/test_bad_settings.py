"""Bad settings fail in one line, with exit status 2, before any world is opened (so nothing moves)."""

import pytest

import armsight.bringup.launch as launch
from armsight.cli.main import main


@pytest.fixture
def no_world(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("the world was opened")

    monkeypatch.setattr(launch, "open_world", refuse)


@pytest.mark.parametrize("argv, words", [
    (["run", "color_recognition", "--color", "purple"], ["unknown colour", "purple"]),
    (["run", "color_threshold", "--color", "mauve"], ["unknown colour", "mauve"]),
    (["run", "color_sorting", "--place", "red=0.6,0.0,0.015"], ["place position of red", "unreachable"]),
    (["run", "color_sorting", "--targets", "red,pink"], ["unknown label", "pink"]),
    (["run", "color_sorting", "--lab-config", "/nonexistent/lab_config.yaml"], ["no such file", "lab_config"]),
    (["run", "object_pose", "--transform", "/nonexistent/transform.yaml"], ["no such file", "transform"]),
    (["run", "path_planning", "--target", "0.6,0,0.05,80"], ["unreachable", "nothing moved"]),
    (["run", "path_planning", "--target", "0,0,0,80"], ["unreachable (the arm would hit its base)", "nothing moved"]),
    (["run", "path_planning", "--target", "0.1,0"], ["--target", "4 comma-separated"]),
    (["run", "no_such_app"], ["unknown app"]),
    (["run", "object_pose", "--camera", "file:x.png", "--mapping", "kinematics"], ["--mapping", "without an arm"]),
])
def test_bad_setting_is_one_line_before_anything_moves(argv, words, no_world, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("armsight: error:")
    for w in words:
        assert w in err


def test_a_broken_config_file_names_the_file(tmp_path, no_world, capsys):
    bad = tmp_path / "lab_config.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    color_range_list:\n      red: {min: [1, 2], max: [3, 4, 5]}\n")
    assert main(["run", "color_recognition", "--lab-config", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(bad) in err
