import json

import cv2
import pytest

from armsight.apps import load_app
from armsight.apps.base import App, AppSpec
from armsight.bringup.launch import RunOptions, run_app
from armsight.errors import ConfigError
from armsight.graph import names as N
from armsight.graph.messages import Image

from .fake_world import fake_world


def test_camera_view_runs_and_writes_its_window(tmp_path):
    world = fake_world()
    res = run_app(load_app("camera_view"), None, world, RunOptions(duration=2.0, out=tmp_path, quiet=True))
    img = cv2.imread(str(tmp_path / "BGR.png"))
    assert img is not None and img.shape == (480, 640, 3)
    assert res.summary["frames"] > 0
    # It went to the observation pose before looking.
    first_move = world.bus.log[0][2]
    assert [p for _, p in first_move[:5]] == list(world.profile.poses.observation)
    assert json.loads((tmp_path / "summary.json").read_text())["app"] == "camera_view"


def test_camera_runs_at_30_fps_of_the_clock():
    world = fake_world()
    stamps = []

    class Watcher(App):
        def start(self):
            self.create_subscription(Image, N.IMAGE_RAW, lambda m: stamps.append(m.header.stamp_s))

    spec = AppSpec("watch", "watch", lambda g, ctx, s: Watcher(g, ctx, "watch"))
    run_app(spec, None, world, RunOptions(duration=1.0, quiet=True))
    assert len(stamps) == 30
    assert stamps[1] - stamps[0] == pytest.approx(1 / 30)


def test_a_still_image_ends_the_run_after_its_frame(tmp_path):
    world = fake_world(frames=1, arm=False)
    res = run_app(load_app("camera_view"), None, world, RunOptions(duration=10.0, out=tmp_path, quiet=True))
    assert res.summary["frames"] == 1 and res.summary["ended"] == "camera ended"
    assert world.clock.now() < 1.0


def test_video_has_frames(tmp_path):
    world = fake_world()
    res = run_app(load_app("camera_view"), None, world,
                  RunOptions(duration=1.0, video=tmp_path / "v.mp4", quiet=True))
    cap = cv2.VideoCapture(str(tmp_path / "v.mp4"))
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    assert n >= 10 and tmp_path / "v.mp4" in res.files


def test_unknown_app_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown app"):
        load_app("no_such_app")
