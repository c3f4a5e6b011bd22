"""``armsight run APP --record DIR`` writes a rosbag2 bag that the rosbags library opens and decodes, holding every
camera frame of the run; ``armsight replay`` on a recorded camera stream detects what the live run did."""

import json
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from armsight.bringup.bag import bag_info, read_messages
from armsight.cli.main import main

pytestmark = pytest.mark.e2e


def _summary(capsys) -> dict:
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines() if line.startswith('{"summary"')]
    assert len(lines) == 1
    return lines[0]["summary"]


def test_color_sorting_bag_opens_in_rosbags_with_every_frame(tmp_path, capsys):
    bag = tmp_path / "bag"
    assert main(["run", "color_sorting", "--duration", "2.5", "--record", str(bag), "--out", str(tmp_path / "out"),
                 "--json"]) in (0, 3)
    summary = _summary(capsys)
    assert (bag / "metadata.yaml").is_file()
    want = {
        "/depth_cam/rgb/image_raw": "sensor_msgs/msg/Image",
        "/depth_cam/rgb/camera_info": "sensor_msgs/msg/CameraInfo",
        "/servo_controller": "servo_controller_msgs/msg/ServosPosition",
        "/controller_manager/servo_states": "servo_controller_msgs/msg/ServoStateList",
        "/color_sorting/image_result": "sensor_msgs/msg/Image",
        "/rosout": "rcl_interfaces/msg/Log",
    }
    counts: dict[str, int] = {}
    with AnyReader([bag]) as reader:  # its types come from the definitions the bag embeds
        types = {c.topic: c.msgtype for c in reader.connections}
        for topic, name in want.items():
            assert types.get(topic) == name, topic
        for conn, _, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic == "/depth_cam/rgb/image_raw":
                assert (msg.height, msg.width, msg.encoding) == (480, 640, "bgr8")
                assert len(msg.data) == msg.step * msg.height
    frames = summary["bag"]["camera_frames"]
    assert frames > 0
    assert counts["/depth_cam/rgb/image_raw"] == frames
    assert counts["/depth_cam/rgb/camera_info"] == frames
    assert counts["/rosout"] >= 1 and counts["/servo_controller"] >= 1 and counts["/color_sorting/image_result"] >= 1
    # armsight's own CDR reads the same bag, and its summary agrees with what was read
    ours = {}
    for topic, _, _ in read_messages(bag):
        ours[topic] = ours.get(topic, 0) + 1
    assert ours == counts
    info = bag_info(bag)
    assert {t.name: t.count for t in info.topics} == counts
    assert info.storage == "mcap" and info.size_bytes > 0


def _objects(bag: Path) -> dict[int, object]:
    return {msg.header.stamp.to_nanoseconds(): msg
            for _, _, msg in read_messages(bag, ["/color_detection/objects"])}


def test_replay_detects_what_the_live_run_did(tmp_path, capsys):
    live, again = tmp_path / "live", tmp_path / "replay"
    assert main(["run", "color_recognition", "--duration", "2.5", "--record", str(live), "--json"]) == 0
    live_summary = _summary(capsys)
    assert main(["replay", str(live), "--app", "color_recognition", "--record", str(again), "--json"]) == 0
    replay_summary = _summary(capsys)
    assert replay_summary["ended"] == "camera ended"
    # the live app looked only once the arm was at its observation pose; the replay sees every recorded frame
    assert replay_summary["frames"] == live_summary["bag"]["camera_frames"]
    seen, replayed = _objects(live), _objects(again)
    assert len(seen) == live_summary["frames"] > 0
    assert any(msg.objects for msg in seen.values())
    for stamp, msg in seen.items():
        assert replayed[stamp] == msg, stamp
