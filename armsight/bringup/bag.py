"""rosbag2 bags: the recorder (``armsight run APP --record DIR``), their summary (``armsight bag info``) and a
camera source that plays one back (``armsight replay``).

A bag is a folder with ``metadata.yaml`` and one MCAP file (profile ``ros2``, each type's complete ``ros2msg``
definition as its schema, CDR payloads), written by the rosbags library's rosbag2 writer; the payloads are
serialised by :mod:`armsight.wire`. The recorder is a node like any other: it subscribes to the topics it
records, so the camera renders every frame while it listens, and under the simulator a recording is a pure
function of the run (the receive time is the graph's clock).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from armsight.errors import ConfigError
from armsight.geometry.camera_model import CameraModel
from armsight.graph import Graph, Node
from armsight.graph import names as N
from armsight.graph.qos import DurabilityPolicy, QoSProfile
from armsight.graph.registry import type_name
from armsight.vision.frame import Frame
from armsight.wire import Message, complete_definition, deserialize, serialize, type_hash
from armsight.wire.camera_info import camera_model
from armsight.wire.image import image_array
from armsight.wire.msgs.rcl_interfaces import Log

NS_PER_S = 1_000_000_000
# A recorder misses nothing in one process; a deep queue says so to a network transport, and latched
# topics (the servo states) reach it from before it joined.
RECORD_QOS = QoSProfile(depth=1000, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def parse_topics(text: str | None) -> list[str] | None:
    """``--topics A,B``: the topics to record (None: every topic)."""
    if text is None:
        return None
    topics = [t.strip() for t in text.split(",") if t.strip()]
    if not topics:
        raise ConfigError("name at least one topic", key="--topics", value=text)
    return topics


class BagRecorder(Node):
    """Records ``topics`` (every topic of the graph when None, plus ``/rosout``) into a new bag at ``path``.

    Topics are looked up when :meth:`start` is called and again with every camera frame, so that a publisher
    declared later is recorded from then on. :meth:`close` finishes the bag (``metadata.yaml`` and the MCAP
    summary); a bag not closed has no ``metadata.yaml``."""

    def __init__(self, graph: Graph, path: Path, topics: Sequence[str] | None = None) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        path = Path(path)
        if path.exists():
            raise ConfigError("the bag folder exists already; rosbag2 writes a new one", key="--record",
                              value=str(path))
        path.parent.mkdir(parents=True, exist_ok=True)
        super().__init__(graph, "rosbag2_recorder")
        self.path = path
        self.wanted = None if topics is None else [graph_name(t) for t in topics]
        self.counts: dict[str, int] = {}
        self.bytes = 0
        self._writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self._subscribed: set[str] = set()
        self._closed = False

    def start(self) -> None:
        if (self.wanted is None or N.ROSOUT in self.wanted) and N.ROSOUT not in self._subscribed:
            self._record(N.ROSOUT, Log)
        self.scan()
        topics = "every topic" if self.wanted is None else ", ".join(self.wanted)
        self.get_logger().info(f"recording {topics} to {self.path}")

    def scan(self) -> None:
        """Subscribe to the topics published now that are recorded and not yet subscribed."""
        for name, entry in list(self.graph.registry.topics.items()):
            if name in self._subscribed or (self.wanted is not None and name not in self.wanted):
                continue
            if not entry.publishers or not issubclass(entry.msg_type, Message):
                continue
            self._record(name, entry.msg_type)

    def _record(self, topic: str, msg_type: type) -> None:
        self._subscribed.add(topic)
        self._connect(topic, type_name(msg_type))
        image = topic == N.IMAGE_RAW

        def on_message(msg: Any) -> None:
            self.write(topic, msg)
            if image:
                self.scan()

        self.create_subscription(msg_type, topic, on_message, RECORD_QOS)

    def write(self, topic: str, msg: Any) -> None:
        if self._closed:
            return
        conn = self._connections.get(topic) or self._connect(topic, msg.TYPE_NAME)
        payload = serialize(msg)
        self._writer.write(conn, int(round(self.get_clock().now() * NS_PER_S)), memoryview(payload))
        self.counts[topic] += 1
        self.bytes += len(payload)

    def _connect(self, topic: str, name: str) -> Any:
        conn = self._connections[topic] = self._writer.add_connection(
            topic, name, msgdef=complete_definition(name), rihs01=type_hash(name))
        self.counts[topic] = 0
        return conn

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._writer.close()

    def summary(self) -> dict[str, Any]:
        return {"path": str(self.path), "messages": sum(self.counts.values()), "topics": dict(self.counts)}


def graph_name(topic: str) -> str:
    return topic if topic.startswith("/") else "/" + topic


# ------------------------------------------------------------------------------------------- reading


@dataclass
class TopicInfo:
    name: str
    type: str
    count: int


@dataclass
class BagInfo:
    path: Path
    topics: list[TopicInfo]
    start_s: float
    end_s: float
    messages: int
    size_bytes: int
    storage: str

    @property
    def duration_s(self) -> float:
        return max(0.0, self.end_s - self.start_s)

    def as_dict(self) -> dict[str, Any]:
        return {"path": str(self.path), "storage": self.storage, "duration_s": round(self.duration_s, 6),
                "start_s": round(self.start_s, 6), "end_s": round(self.end_s, 6), "messages": self.messages,
                "size_bytes": self.size_bytes,
                "topics": [{"name": t.name, "type": t.type, "count": t.count} for t in self.topics]}


def _reader(path: Path) -> Any:
    from rosbags.rosbag2 import Reader

    path = Path(path)
    if not (path / "metadata.yaml").is_file():
        raise ConfigError("not a rosbag2 bag (no metadata.yaml)", key="bag", value=str(path))
    return Reader(path)


def bag_info(path: Path) -> BagInfo:
    """What ``metadata.yaml`` and the storage say about a bag."""
    with _reader(path) as reader:
        topics = sorted((TopicInfo(c.topic, c.msgtype, c.msgcount) for c in reader.connections),
                        key=lambda t: t.name)
        size = sum(p.stat().st_size for p in Path(path).iterdir() if p.is_file())
        meta = yaml.safe_load((Path(path) / "metadata.yaml").read_text())
        storage = str(meta.get("rosbag2_bagfile_information", {}).get("storage_identifier", ""))
        return BagInfo(Path(path), topics, reader.start_time / NS_PER_S, reader.end_time / NS_PER_S,
                       reader.message_count, size, storage)


def read_messages(path: Path, topics: Sequence[str] | None = None) -> Iterator[tuple[str, int, Any]]:
    """(topic, receive time in ns, message) for every message of ``topics`` (all when None), in time order,
    deserialised by :mod:`armsight.wire`."""
    with _reader(path) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for conn, t, raw in reader.messages(connections=conns):
            yield conn.topic, t, deserialize(raw, conn.msgtype)


class BagCamera:
    """A camera source that plays a bag's image and camera-info topics: every recorded frame in order, with
    its recorded stamp and the camera info recorded last before it."""

    def __init__(self, path: Path, image_topic: str = N.IMAGE_RAW, info_topic: str = N.CAMERA_INFO) -> None:
        info = bag_info(path)
        names = {t.name for t in info.topics}
        for topic in (image_topic, info_topic):
            if topic not in names:
                raise ConfigError(f"the bag has no {topic}", key="bag", value=str(path))
        self.path = Path(path)
        self.frame_count = next(t.count for t in info.topics if t.name == image_topic)
        first = next((m for _, _, m in read_messages(path, [info_topic])), None)
        if first is None:
            raise ConfigError(f"the bag has no message on {info_topic}", key="bag", value=str(path))
        self.first_info = camera_model(first)
        self._messages = read_messages(path, [image_topic, info_topic])
        self._image_topic = image_topic
        self._model: CameraModel | None = None
        self.stamps: list[float] = []  # of the frames read so far
        self.seq = 0

    @property
    def info(self) -> CameraModel | None:
        return self._model

    def read(self) -> Frame | None:
        for topic, _, msg in self._messages:
            if topic != self._image_topic:
                self._model = camera_model(msg)
                continue
            if self._model is None:
                continue  # a frame before any camera info cannot be located; the live app skipped it too
            stamp = msg.header.stamp_s
            self.seq += 1
            self.stamps.append(stamp)
            return Frame(np.array(image_array(msg)), self._model, stamp, self.seq)
        return None

    def close(self) -> None:
        self._messages.close()  # type: ignore[attr-defined]


def frame_timing(path: Path, image_topic: str = N.IMAGE_RAW) -> tuple[float, float, int]:
    """(first stamp, frame period, frames) of a bag's camera stream, from the image headers."""
    stamps = [msg.header.stamp_s for _, _, msg in read_messages(path, [image_topic])]
    if not stamps:
        raise ConfigError(f"the bag has no frames on {image_topic}", key="bag", value=str(path))
    period = float(np.median(np.diff(stamps))) if len(stamps) > 1 else 1.0 / 30.0
    return stamps[0], period, len(stamps)
