"""a topic's type and how many publishers and subscriptions it has, like ``ros2 topic info``"""

from __future__ import annotations

import argparse

from armsight.cli._ros2 import add_session_arguments, check_name, read_graph
from armsight.errors import ConfigError
from armsight.transport.zenoh.liveliness import EntityKind


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("topic", help="a topic name, e.g. /depth_cam/rgb/image_raw")
    add_session_arguments(parser)
    parser.add_argument("-v", "--verbose", action="store_true", help="each endpoint's node and QoS too")


def main(args: argparse.Namespace) -> int:
    topic = check_name(args.topic, "topic")
    view = read_graph(args)
    pubs = view.endpoints_of(topic, EntityKind.PUBLISHER)
    subs = view.endpoints_of(topic, EntityKind.SUBSCRIPTION)
    if not pubs and not subs:
        raise ConfigError("unknown topic (no publisher or subscription in the domain)", key="topic", value=topic)
    types = sorted({e.ros_type for e in (*pubs, *subs)})
    print(f"Type: {', '.join(types)}")
    print(f"Publisher count: {len(pubs)}")
    if args.verbose:
        _endpoints(pubs)
    print(f"Subscription count: {len(subs)}")
    if args.verbose:
        _endpoints(subs)
    return 0


def _endpoints(endpoints) -> None:
    for e in endpoints:
        q = e.qos
        print(f"  Node: {e.node.fully_qualified_name}  Type: {e.ros_type}  Hash: {e.type_hash}")
        print(f"    QoS: {q.reliability.name.lower()}, {q.durability.name.lower()}, "
              f"{q.history.name.lower()} {q.depth}")
