"""list the nodes of every rmw_zenoh peer in the domain (armsight or ROS 2), like ``ros2 node list``"""

from __future__ import annotations

import argparse

from armsight.cli._ros2 import add_session_arguments, read_graph


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_session_arguments(parser)


def main(args: argparse.Namespace) -> int:
    for name in read_graph(args).node_names():
        print(name)
    return 0
