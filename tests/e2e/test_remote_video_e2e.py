"""A remote app on simulated time behaves as in one process (issue 12): ``armsight run color_sorting --robot
remote --transport zenoh`` against ``bringup --sim`` sorts the same blocks as the same seed in one process, and
its ``runs/<time>/video.mp4`` holds the frames bringup's camera sent it, annotated by the app as in one process.
Separate processes, a router on 127.0.0.1 at a free port."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

from armsight.cli.main import main
from tests.e2e.test_split_deployment_e2e import WAIT_S, Router, bringup, remote_app

pytestmark = pytest.mark.e2e


def status_text_pixels(frame: np.ndarray) -> int:
    """Near-white pixels where color_sorting writes ``placed N  skipped M`` on its result image (white,
    from (10, 22)); the wrist camera's own view there is the table or the board's black rim."""
    return int((frame[8:28, 10:250] > 215).all(axis=2).sum())


def placed_blocks(summary: dict) -> list[tuple[str, list[float]]]:
    return sorted((r["label"], r["from"]) for r in summary["results"] if r["result"] == "placed")


def test_a_remote_run_sorts_as_one_process_does_and_its_video_holds_the_frames(tmp_path, monkeypatch, capsys):
    # The same seed in one process: the blocks it places, and where it found them.
    assert main(["run", "color_sorting", "--seed", "0", "--json", "--out", str(tmp_path / "one")]) == 0
    capsys.readouterr()
    alone = json.loads((tmp_path / "one" / "summary.json").read_text())
    monkeypatch.chdir(tmp_path)  # the remote app's runs/<time>/ lands here (the child starts in this folder)
    router = Router()
    try:
        world = bringup(router, seed=0)
        try:
            app = remote_app(router)
            try:
                app.wait_for(r'"summary"', timeout=WAIT_S)
                assert app.finish() == 0, app.text()
            finally:
                app.stop()
        finally:
            world.stop()
    finally:
        router.proc.stop()
    (run_dir,) = (tmp_path / "runs").iterdir()
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["frames"] > 0  # the app saw bringup's camera
    # The same blocks placed, each found where one process found it (a frame or two later: a few mm).
    ours, theirs = placed_blocks(summary), placed_blocks(alone)
    assert [label for label, _ in ours] == [label for label, _ in theirs] and len(ours) == alone["blocks"] == 9
    for label in {label for label, _ in ours}:
        for xy in (xy for lab, xy in ours if lab == label):
            nearest = min(math.dist(xy, other) for lab, other in theirs if lab == label)
            assert nearest < 0.01, (label, xy, theirs)
    cap = cv2.VideoCapture(str(run_dir / "video.mp4"))
    assert cap.isOpened()
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    cap.release()
    assert len(frames) > 0 and len(frames) == summary["video_frames"]
    for frame in frames:
        assert frame.shape == (480, 640, 3)  # the wrist panel alone: the simulator is bringup's
        # a scene, not a black or one-colour frame (a close-up of one block still varies by tens of levels;
        # a blank frame only by the codec's noise)
        assert frame.mean() > 10.0 and frame.std() > 5.0
    # The wrist camera's view changes as the arm moves to its observation pose and on to a block.
    assert max(np.abs(f.astype(int) - frames[0].astype(int)).mean() for f in frames) > 10.0
    # The app's result image (its status line) is in the video, not only the raw camera.
    assert sum(status_text_pixels(f) > 50 for f in frames) > 0
