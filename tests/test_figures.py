import json

from armsight.figures import print_figures

FIGURES = {"frames": 60, "ms_per_frame_median": 4.267, "gl_backend": "egl", "missing": None}


def test_json_is_one_line_that_reads_back(capsys):
    print_figures(FIGURES, as_json=True)
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and json.loads(out) == FIGURES


def test_text_is_one_figure_a_line(capsys):
    print_figures(FIGURES, as_json=False)
    assert capsys.readouterr().out.splitlines() == ["frames: 60", "ms_per_frame_median: 4.267", "gl_backend: egl",
                                                    "missing: None"]
    print_figures(FIGURES, as_json=False, width=24)
    lines = capsys.readouterr().out.splitlines()
    assert lines[1] == "ms_per_frame_median" + " " * 5 + " 4.267"
    assert all(line[24] == " " and line[:24].rstrip() in FIGURES for line in lines)
