"""a dashboard attached to running graphs on the network: armsight dashboard --transport zenoh [--connect ...]

The page of ``armsight run APP --dashboard``, served for graphs in other processes or on other machines (an
``armsight bringup`` on the Jetson, ``armsight run ... --transport zenoh``, ROS 2 nodes under rmw_zenoh): every
image topic, the arm's state, the apps' events (their ``~/events`` topics) and logs (``/rosout``), a form for
every service. The dashboard is a graph node of its own in this process; what it sees of the others comes from
the Zenoh session's liveliness tokens as they appear and go.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any

from armsight.errors import ConfigError

SPIN_S = 0.01  # the dashboard's executor wakes at least this often for the server's calls


class ZenohView:
    """Other graphs' topics and services (names and types) and nodes, as a Zenoh session's liveliness tokens
    say now; this session's own are left out (the dashboard's graph knows those)."""

    def __init__(self, session: Any) -> None:
        self.session = session
        self._watch = session.watch_graph()

    def _endpoints(self) -> list[Any]:
        own = self.session.zid
        return [e for e in self._watch.snapshot().endpoints.values() if e.node.zid != own]

    def topics(self) -> dict[str, str]:
        return {e.name: e.ros_type for e in self._endpoints() if e.kind.is_topic and e.kind.name == "PUBLISHER"}

    def services(self) -> dict[str, tuple[str, str]]:
        return {e.name: (e.ros_type, e.node.fully_qualified_name) for e in self._endpoints()
                if not e.kind.is_topic and e.kind.name == "SERVICE"}

    def nodes(self) -> list[str]:
        own = self.session.zid
        return sorted({n.fully_qualified_name for n in self._watch.snapshot().nodes.values() if n.zid != own})

    def close(self) -> None:
        self._watch.close()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from armsight.bringup.transport_options import add_transport_arguments

    add_transport_arguments(parser)
    group = parser.add_argument_group("dashboard")
    group.add_argument("--host", default="127.0.0.1",
                       help="address the dashboard listens on (default 127.0.0.1; any other needs a token)")
    group.add_argument("--port", type=int, default=8080, help="the dashboard's port (0: any free one)")
    group.add_argument("--token", default=None,
                       help="the token every request must carry (generated and printed when another --host "
                            "is given without one)")
    group.add_argument("--duration", type=float, default=None, help="wall seconds to serve (default: until stopped)")


def main(args: argparse.Namespace) -> int:
    from armsight.bringup.transport_options import open_transport, transport_options
    from armsight.devices.clock import WallClock
    from armsight.graph import Graph
    from armsight.web.attach import check_port, dashboard_token
    from armsight.web.bridge import GraphBridge
    from armsight.web.server import DashboardServer

    options = transport_options(args)
    if not options.zenoh:
        raise ConfigError("the dashboard attaches to graphs elsewhere over Zenoh: give --transport zenoh",
                          key="--transport", value=options.kind)
    check_port(args.port)
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        raise ConfigError("must be > 0 seconds", key="--duration", value=args.duration)
    token = dashboard_token(args.host, args.token)
    transport = open_transport(options)
    graph = Graph(WallClock(), transport=transport)
    view = ZenohView(transport.session)
    server = None
    try:
        bridge = GraphBridge(graph, None, remote=view)
        server = DashboardServer(bridge, host=args.host, port=args.port, token=token).start()
        print(f"armsight: dashboard at {server.url}", file=sys.stderr, flush=True)
        if token is not None:
            print(f"armsight: dashboard token: {token}", file=sys.stderr, flush=True)
        until = math.inf if args.duration is None else graph.clock.now() + args.duration
        # Wakes every SPIN_S at the latest: the server's calls come in through the thread-safe entry.
        graph.run(until=until, advance=lambda s: time.sleep(min(s, SPIN_S)))
    finally:
        if server is not None:
            server.stop()
        view.close()
        graph.close()
    return 0
