import numpy as np
import pytest

from armsight.cli.main import main
from armsight.eval.tracking import _project_box


def test_project_box_bounds_the_projected_points():
    K = np.array([[450.0, 0, 320], [0, 450.0, 240], [0, 0, 1]])
    T = np.eye(4)  # camera at the origin looking along +z
    pts = np.array([[-0.01, -0.01, 0.2], [0.01, 0.01, 0.2]])
    assert _project_box(pts, T, K) == (297, 217, 45, 45)


def test_eval_cli_rejects_bad_input(capsys):
    with pytest.raises(SystemExit):
        main(["eval", "tracking", "--app", "color_sorting"])
    assert main(["eval", "tracking", "--app", "color_tracking", "--duration", "1", "--settle", "2"]) == 2
    assert "settle" in capsys.readouterr().err
    assert main(["eval", "tracking", "--app", "kcf_tracking", "--", "--roi", "1,2"]) == 2
    assert "--roi" in capsys.readouterr().err
