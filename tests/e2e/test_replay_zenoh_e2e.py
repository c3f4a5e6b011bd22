"""``armsight replay DIR --app NAME --transport zenoh`` (issue 12): a recorded run's camera and the app's results
on rmw_zenoh, seen from other processes with the recorded content. The replay, the router and ``armsight
topic echo`` are child processes (the router on 127.0.0.1 at a free port); this test's own Zenoh session
subscribes as a ROS 2 tool would. Nothing leaves loopback."""

from __future__ import annotations

import json
import threading
import time

import numpy as np
import pytest

from armsight.bringup.bag import read_messages
from armsight.cli.main import main
from armsight.graph import names as N
from armsight.transport.zenoh.config import SessionSettings
from armsight.transport.zenoh.liveliness import EntityKind
from armsight.transport.zenoh.qos import IMAGE_QOS, RELIABLE_QOS
from armsight.transport.zenoh.session import ZenohSession
from armsight.wire import deserialize, type_hash
from tests.e2e.test_split_deployment_e2e import WAIT_S, Proc, Router

pytestmark = pytest.mark.e2e

OBJECTS = "/color_detection/objects"
TOPICS = {N.IMAGE_RAW: ("sensor_msgs/msg/Image", IMAGE_QOS),
          N.CAMERA_INFO: ("sensor_msgs/msg/CameraInfo", IMAGE_QOS),
          OBJECTS: ("armsight_msgs/msg/ObjectsInfo", RELIABLE_QOS)}


class Listener:
    """This test's session: every sample of ``TOPICS`` kept as it arrives (raw; decoded afterwards)."""

    def __init__(self, router: Router) -> None:
        self.session = ZenohSession(SessionSettings.from_flags(connect=[router.endpoint],
                                                               listen=["tcp/127.0.0.1:0"]), domain_id=0)
        self.node = self.session.create_node("replay_watch")
        self.got: dict[str, list[bytes]] = {topic: [] for topic in TOPICS}
        self._lock = threading.Lock()
        self.subs = [self._subscribe(topic, *spec) for topic, spec in TOPICS.items()]

    def _subscribe(self, topic: str, ros_type: str, qos):
        def on_arrival() -> None:
            with self._lock:
                while (sample := sub.take()) is not None:
                    self.got[topic].append(sample.payload)

        sub = self.node.create_subscription(topic, ros_type, type_hash(ros_type), qos, on_arrival)
        return sub

    def messages(self, topic: str) -> list:
        with self._lock:
            raw = list(self.got[topic])
        return [deserialize(p, TOPICS[topic][0]) for p in raw]

    def close(self) -> None:
        self.session.close()


def _others_subscribe(watcher, topic: str) -> bool:
    subs = watcher.snapshot().endpoints_of(topic, EntityKind.SUBSCRIPTION)
    return any(e.node.name != "replay_watch" for e in subs)


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _recorded(bag, topic: str) -> dict[int, object]:
    return {_stamp_ns(msg): msg for _, _, msg in read_messages(bag, [topic])}


def test_a_replay_on_zenoh_is_seen_from_other_processes_with_the_recorded_content(tmp_path, capsys):
    live = tmp_path / "live"
    assert main(["run", "color_recognition", "--duration", "2.5", "--record", str(live), "--json"]) == 0
    capsys.readouterr()
    images, infos, objects = (_recorded(live, t) for t in (N.IMAGE_RAW, N.CAMERA_INFO, OBJECTS))
    assert images and infos and any(m.objects for m in objects.values())

    router = Router()
    listener = Listener(router)
    echo = Proc("topic", "echo", OBJECTS, "armsight_msgs/msg/ObjectsInfo", "--connect", router.endpoint)
    try:
        # Both watchers are on the router before the replay starts (its frames go out from its first tick).
        watcher = listener.session.watch_graph()
        deadline = time.monotonic() + WAIT_S
        while not (listener.session.routers() and _others_subscribe(watcher, OBJECTS)):
            assert time.monotonic() < deadline and echo.proc.poll() is None, echo.text()
            time.sleep(0.05)
        watcher.close()
        replay = Proc("replay", str(live), "--app", "color_recognition", "--transport", "zenoh", "--connect",
                      router.endpoint, "--json")
        try:
            assert replay.finish() == 0, replay.text()
        finally:
            replay.stop()
        summary = json.loads(next(line for line in replay.out if line.startswith('{"summary"')))["summary"]
        assert summary["ended"] == "camera ended" and summary["frames"] == len(images)
        # The last samples may still be on their way when the replay's process has ended.
        deadline = time.monotonic() + 30
        while not (listener.got[N.IMAGE_RAW] and listener.got[OBJECTS]) and time.monotonic() < deadline:
            time.sleep(0.1)
        echo.wait_for(r"label: red", timeout=60)
    finally:
        echo.stop()
        listener.close()
        router.proc.stop()

    # The camera: recorded frames, pixel for pixel, in their order (best effort, keep last 1: a frame may be
    # overtaken by the next, never changed).
    got_images = listener.messages(N.IMAGE_RAW)
    assert len(got_images) > 1, "a stream, not one frame"
    stamps = [_stamp_ns(m) for m in got_images]
    assert stamps == sorted(set(stamps))
    for msg in got_images:
        want = images[_stamp_ns(msg)]
        assert (msg.height, msg.width, msg.encoding, msg.step, msg.header.frame_id) == (
            want.height, want.width, want.encoding, want.step, want.header.frame_id)
        assert np.asarray(msg.data).tobytes() == np.asarray(want.data).tobytes()
    # The camera info beside each frame is the recorded one.
    got_infos = listener.messages(N.CAMERA_INFO)
    assert got_infos
    for msg in got_infos:
        want = infos[_stamp_ns(msg)]
        assert (msg.width, msg.height, list(msg.k), list(msg.d)) == (want.width, want.height, list(want.k),
                                                                     list(want.d))
    # The app's detections on those frames are what the live run recorded (the live app looked only from its
    # observation pose: the frames it did not look at have no recorded detections to compare).
    got_objects = listener.messages(OBJECTS)
    both = [m for m in got_objects if _stamp_ns(m) in objects]
    assert both and any(m.objects for m in both)
    for msg in both:
        assert msg == objects[_stamp_ns(msg)], _stamp_ns(msg)
    # armsight topic echo, another process, printed them as YAML.
    assert echo.saw(r"^objects:$") and echo.saw(r"kind: color")
