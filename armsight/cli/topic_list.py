"""list the topics of every rmw_zenoh peer in the domain (armsight or ROS 2), like ``ros2 topic list``"""

from __future__ import annotations

import argparse

from armsight.cli._ros2 import add_session_arguments, print_names_and_types, read_graph


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_session_arguments(parser)
    parser.add_argument("-t", "--show-types", action="store_true", help="each topic's type after it")


def main(args: argparse.Namespace) -> int:
    print_names_and_types(read_graph(args).topic_names_and_types(), args.show_types)
    return 0
