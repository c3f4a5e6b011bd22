"""The vision apps on a still image through --camera file: (no arm, no simulator)."""

import json

import cv2
import numpy as np
import pytest

from armsight.cli.main import main
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")


@pytest.fixture(scope="module")
def still(tmp_path_factory):
    """A wrist view of the default scene from the observation pose, as a file."""
    from armsight.sim.scenario import ScenarioConfig
    from armsight.sim.workcell import Workcell

    with Workcell(ScenarioConfig(seed=0), profile=JETARM) as cell:
        cell.set_pose([500, 520, 210, 50, 500])
        image = cell.render_wrist()
        truth = cell.ground_truth().blocks
    path = tmp_path_factory.mktemp("still") / "wrist.png"
    cv2.imwrite(str(path), image)
    return path, truth


@pytest.mark.parametrize("app, window", [("camera_view", "BGR"), ("color_space", "lab_image"),
                                         ("color_threshold", "mask"), ("color_recognition", "result_image"),
                                         ("perspective", "perspective")])
def test_vision_app_on_a_still_image(app, window, still, tmp_path):
    path, _ = still
    assert main(["run", app, "--camera", f"file:{path}", "--duration", "0.3", "--out", str(tmp_path)]) == 0
    assert cv2.imread(str(tmp_path / f"{window}.png")) is not None


def test_color_recognition_finds_the_red_block_in_the_file(still, tmp_path):
    path, _ = still
    assert main(["run", "color_recognition", "--camera", f"file:{path}", "--color", "red", "--duration", "0.3",
                 "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["frames_found"] == summary["frames"] > 0


def test_object_pose_locates_blocks_of_the_file(still, tmp_path):
    path, truth = still
    assert main(["run", "object_pose", "--camera", f"file:{path}", "--duration", "0.3", "--out", str(tmp_path)]) == 0
    found = json.loads((tmp_path / "summary.json").read_text())["objects"]
    for label in ("red", "green", "blue", "tag1", "tag2", "tag3"):
        true = [b.position[:2] for b in truth if b.label == label]
        seen = [(o["x"], o["y"]) for o in found if o["label"] == label]
        assert true and seen
        # within 5 mm of a block of that label
        assert min(np.hypot(s[0] - t[0], s[1] - t[1]) for s in seen for t in true) < 0.005, label
