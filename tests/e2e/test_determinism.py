"""A run under the simulator is a pure function of (app, seed, settings): two runs with the same seed leave
byte-identical summaries, PNGs and videos."""

import shutil
from pathlib import Path

import pytest

from armsight.cli.main import main

pytestmark = pytest.mark.e2e


def _run(tmp: Path, argv: list[str], capsys) -> dict[str, bytes]:
    # One folder for both runs: the summary records the options, --out among them.
    out = tmp / "run"
    # 3: the duration ran out while the app was at work (a sort cut short, a tracker never done).
    assert main([*argv, "--out", str(out), "--video", str(out / "video.mp4"), "--json"]) in (0, 3)
    files = {p.name: p.read_bytes() for p in sorted(out.iterdir())}
    files["stdout"] = capsys.readouterr().out.encode()
    shutil.rmtree(out)
    return files


@pytest.mark.parametrize("argv", [
    ["run", "color_sorting", "--seed", "3", "--duration", "6"],  # the first block is placed at about 5 s
    ["run", "color_tracking", "--seed", "1", "--duration", "4"],
], ids=["color_sorting", "color_tracking"])
def test_same_seed_same_bytes(tmp_path, capsys, argv):
    first = _run(tmp_path, argv, capsys)
    second = _run(tmp_path, argv, capsys)
    assert {"summary.json", "video.mp4", "result_image.png"} <= set(first)
    assert len(first["video.mp4"]) > 0
    if "color_sorting" in argv:
        assert b'"event": "placed"' in first["stdout"]  # the run got as far as a placed block
    for name in first:
        assert first[name] == second[name], name
