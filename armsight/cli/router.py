"""run a Zenoh router (for --transport zenoh and ROS 2 peers using rmw_zenoh) until Ctrl-C or SIGTERM

By default it listens on tcp/127.0.0.1:7447, this machine only (network services bind to loopback unless
asked). To let other machines in (a laptop watching the Jetson, ROS 2 nodes elsewhere) say so:
``armsight router --listen tcp/0.0.0.0:7447``. Zenoh traffic is neither authenticated nor encrypted.
"""

from __future__ import annotations

import argparse
import sys
import time

from armsight.transport.zenoh.config import DEFAULT_ROUTER_ENDPOINT


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__.split("\n", 1)[1].strip()
    parser.add_argument(
        "--listen", action="append", default=None, metavar="ENDPOINT",
        help=f"where to listen, PROTOCOL/HOST:PORT (repeatable; default {DEFAULT_ROUTER_ENDPOINT}, loopback "
             "only; tcp/0.0.0.0:7447 accepts other machines)")


def main(args: argparse.Namespace) -> int:
    from armsight.transport.zenoh.config import router_settings

    settings = router_settings(args.listen or ())  # a bad endpoint is a ConfigError before anything opens
    from armsight.transport.zenoh.router import ZenohRouter

    router = ZenohRouter([str(e) for e in settings.listen])
    try:
        print(f"armsight router: zid {router.zid}, listening on {', '.join(router.locators())}", flush=True)
        if not settings.loopback_only:
            print("armsight router: reachable from other machines (no authentication, no encryption)",
                  file=sys.stderr, flush=True)
        # Runs until a signal: the CLI turns SIGTERM and Ctrl-C into exceptions (exit 143 and 130). Python runs
        # the handler when this thread wakes; short sleeps bound that should a signal ever land on another thread.
        while True:
            time.sleep(1.0)
    finally:
        router.close()
        print("armsight router: stopped", flush=True)
