"""list the services of every rmw_zenoh peer in the domain (armsight or ROS 2), like ``ros2 service list``"""

from __future__ import annotations

import argparse

from armsight.cli._ros2 import add_session_arguments, graph_now, open_session


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_session_arguments(parser)
    parser.add_argument("-t", "--show-types", action="store_true", help="each service's type after it")


def main(args: argparse.Namespace) -> int:
    session = open_session(args)
    try:
        services = graph_now(session).service_names_and_types()
    finally:
        session.close()
    for name, types in services.items():
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0
