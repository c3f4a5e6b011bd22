"""A subscription for the ``topic echo`` and ``topic hz`` commands: the topic's type and QoS found or
given, messages drained on the main thread (so Ctrl-C and SIGTERM stop it at once)."""

from __future__ import annotations

import argparse
import threading
from collections.abc import Iterator

from armsight.cli._ros2 import RosType, check_name, resolve_type, wait_topic_endpoint
from armsight.transport.zenoh.qos import RELIABLE_QOS, Durability, QoSProfile, Reliability


def add_topic_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("topic", help="a topic name, e.g. /depth_cam/rgb/image_raw")
    parser.add_argument("type", nargs="?", default=None,
                        help="its type, e.g. sensor_msgs/msg/Image (default: what its publishers advertise)")


class TopicReader:
    """A node with one subscription; ``messages()`` yields what arrives, as :class:`ReceivedMessage`."""

    def __init__(self, session, args: argparse.Namespace, node_name: str, depth: int) -> None:
        self.topic = check_name(args.topic, "topic")
        qos = RELIABLE_QOS
        if args.type is None:
            endpoint = wait_topic_endpoint(session, self.topic, timeout=None)
            type_name = endpoint.ros_type
            # A transient-local publisher keeps its last samples for late joiners: ask for them as ros2 does.
            qos = QoSProfile(reliability=endpoint.qos.reliability if endpoint.qos.best_effort else Reliability.RELIABLE,
                             durability=endpoint.qos.durability if endpoint.qos.durability == Durability.TRANSIENT_LOCAL
                             else Durability.VOLATILE)
        else:
            type_name = args.type
        self.type: RosType = resolve_type(type_name, want_service=False)
        self._wake = threading.Event()
        self.node = session.create_node(node_name)
        self.sub = self.node.create_subscription(
            self.topic, self.type.name, self.type.type_hash,
            QoSProfile(reliability=qos.reliability, durability=qos.durability, depth=depth), self._wake.set)

    def messages(self, idle: bool = False) -> Iterator:
        """Each message as it arrives; with ``idle``, also ``None`` whenever nothing came for a moment."""
        while True:
            self._wake.wait(0.2)  # a short wait, so a signal is handled promptly
            self._wake.clear()
            got = False
            while (msg := self.sub.take()) is not None:
                got = True
                yield msg
            if idle and not got:
                yield None
