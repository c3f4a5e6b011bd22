"""armsight bringup's and --transport's refusals: one line, exit 2, before anything opens."""

import pytest

from armsight.cli.main import main


@pytest.mark.parametrize("argv, words", [
    (["bringup", "--transport", "inprocess"], ["--transport", "needs --transport zenoh"]),
    (["bringup", "--robot", "remote"], ["--robot", "--sim or --robot board:PORT"]),
    (["bringup", "--sim", "--camera", "usb:0"], ["--camera"]),
    (["bringup", "--robot", "board:/dev/rrc", "--realism", "harsh"], ["--realism"]),
    (["bringup", "--connect", "nonsense"], ["--connect", "PROTOCOL/HOST:PORT"]),
    (["run", "color_sorting", "--robot", "remote", "--transport", "zenoh", "--zenoh-mode", "client", "--listen",
      "tcp/127.0.0.1:0"], ["--listen", "a Zenoh client listens nowhere"]),
    (["run", "color_sorting", "--robot", "remote"], ["--transport", "add --transport zenoh"]),
    (["run", "color_sorting", "--robot", "remote", "--transport", "zenoh", "--camera", "usb:0"], ["--camera"]),
])
def test_refused_in_one_line(argv, words, capsys):
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("armsight: error: "), err
    for w in words:
        assert w in lines[0], err


def test_bringup_help_names_the_flags(capsys):
    with pytest.raises(SystemExit):
        main(["bringup", "--help"])
    out = capsys.readouterr().out
    for flag in ("--sim", "--robot", "--camera", "--transport", "--connect", "--listen", "--zenoh-mode", "--ros-distro",
                 "--scene"):
        assert flag in out
