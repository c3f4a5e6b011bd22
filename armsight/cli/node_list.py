"""list the nodes of every rmw_zenoh peer in the domain (armsight or ROS 2), like ``ros2 node list``"""

from __future__ import annotations

import argparse

from armsight.cli._ros2 import add_session_arguments, graph_now, open_session


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_session_arguments(parser)


def main(args: argparse.Namespace) -> int:
    session = open_session(args)
    try:
        nodes = graph_now(session).node_names()
    finally:
        session.close()
    for name in nodes:
        print(name)
    return 0
