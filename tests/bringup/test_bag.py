"""The bag recorder on a world without physics: what --topics picks, the frames it holds, bag info, and a bag
played back as a camera."""

import json

import numpy as np
import pytest

from armsight.bringup.bag import BagCamera, BagRecorder, bag_info, parse_topics, read_messages
from armsight.bringup.nodes import CameraNode, ServoControllerNode
from armsight.cli.main import main
from armsight.errors import ConfigError
from armsight.graph import Graph
from tests.bringup.fake_world import INFO, fake_world, test_image


def _record(path, topics=None, seconds=0.5):
    world = fake_world()
    graph = Graph(world.clock)
    camera = CameraNode(graph, world, fps=10.0)
    ServoControllerNode(graph, world, state_hz=20.0)
    bag = BagRecorder(graph, path, topics)
    bag.start()
    graph.run(until=seconds)
    bag.close()
    graph.close()
    return camera, bag


def test_every_topic_and_every_frame(tmp_path):
    camera, bag = _record(tmp_path / "bag")
    info = bag_info(tmp_path / "bag")
    counts = {t.name: t.count for t in info.topics}
    assert counts["/depth_cam/rgb/image_raw"] == camera.frames == 5
    assert counts["/depth_cam/rgb/camera_info"] == 5
    assert counts["/controller_manager/servo_states"] >= 10
    assert counts["/rosout"] == 1  # the recorder says what it records
    assert info.storage == "mcap" and info.duration_s > 0
    (_, _, first), *_ = read_messages(tmp_path / "bag", ["/depth_cam/rgb/image_raw"])
    assert bytes(first.data) == test_image().tobytes()


def test_topics_pick_what_is_recorded(tmp_path):
    camera, bag = _record(tmp_path / "bag", parse_topics("/controller_manager/servo_states, rosout"))
    assert {t.name for t in bag_info(tmp_path / "bag").topics} == {
        "/controller_manager/servo_states", "/rosout"}
    assert camera.frames == 0  # nobody watched the camera, so it never rendered


def test_bad_topics_and_an_existing_folder_are_refused(tmp_path):
    with pytest.raises(ConfigError):
        parse_topics(" , ")
    (tmp_path / "bag").mkdir()
    with pytest.raises(ConfigError):
        BagRecorder(Graph(fake_world().clock), tmp_path / "bag")
    with pytest.raises(ConfigError):
        bag_info(tmp_path)


def test_bag_camera_plays_the_frames_back(tmp_path):
    _record(tmp_path / "bag")
    cam = BagCamera(tmp_path / "bag")
    frames = []
    while (f := cam.read()) is not None:
        frames.append(f)
    cam.close()
    assert len(frames) == cam.frame_count == 5
    assert np.array_equal(frames[0].image, test_image())
    assert np.array_equal(frames[0].info.K, INFO.K) and cam.first_info.width == 640
    assert [round(f.stamp, 6) for f in frames] == [0.1, 0.2, 0.3, 0.4, 0.5]


def test_bag_info_command(tmp_path, capsys):
    _record(tmp_path / "bag")
    assert main(["bag", "info", str(tmp_path / "bag"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {t["name"]: t["type"] for t in out["topics"]}["/depth_cam/rgb/image_raw"] == "sensor_msgs/msg/Image"
    assert main(["bag", "info", str(tmp_path)]) == 2
