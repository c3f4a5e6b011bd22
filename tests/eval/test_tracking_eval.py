import pytest

from armsight.cli.main import main


def test_eval_cli_rejects_bad_input(capsys):
    with pytest.raises(SystemExit):
        main(["eval", "tracking", "--app", "color_sorting"])
    assert main(["eval", "tracking", "--app", "color_tracking", "--duration", "1", "--settle", "2"]) == 2
    assert "settle" in capsys.readouterr().err
    assert main(["eval", "tracking", "--app", "kcf_tracking", "--", "--roi", "1,2"]) == 2
    assert "--roi" in capsys.readouterr().err
