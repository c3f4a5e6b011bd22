"""publish a message given as YAML, like ``ros2 topic pub TOPIC TYPE '{data: hi}'``

Publishes at ``--rate`` (default 1 Hz) until Ctrl-C, or ``--times N`` messages, or one with ``--once``.
With ``--once`` or ``--times`` it first waits for a subscription to match (``-w``), so the message is not
published to nobody, as ros2 does.
"""

from __future__ import annotations

import argparse
import time

from armsight.cli._ros2 import add_session_arguments, command_node, message_repr, typed_values
from armsight.errors import ConfigError

# A put is queued for Zenoh's I/O threads: this long is left to them before the session closes.
FLUSH_S = 0.3


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__.split("\n", 1)[1].strip()
    parser.add_argument("topic", help="a topic name, e.g. /chatter")
    parser.add_argument("type", help="its type, e.g. std_msgs/msg/String")
    parser.add_argument("values", nargs="?", default="", help="the message as YAML, e.g. '{data: hi}'")
    add_session_arguments(parser)
    parser.add_argument("--once", "-1", action="store_true", help="publish one message and exit")
    parser.add_argument("--times", "-t", type=int, default=None, metavar="N", help="publish N messages and exit")
    parser.add_argument("--rate", "-r", type=float, default=1.0, metavar="HZ", help="messages a second (default 1)")
    parser.add_argument("--wait-matching-subscriptions", "-w", type=int, default=None, metavar="N",
                        help="wait for N matching subscriptions first (default 1 with --once/--times, else 0)")
    parser.add_argument("--max-wait-time-secs", type=float, default=None, metavar="S",
                        help="give up waiting for subscriptions after S seconds (default: wait on)")


def main(args: argparse.Namespace) -> int:
    topic, ros_type, msg = typed_values(args.topic, "topic", args.type, args.values)
    times = 1 if args.once else args.times
    if times is not None and times < 1:
        raise ConfigError("--times must be at least 1", key="--times", value=times)
    if not args.rate > 0:
        raise ConfigError("--rate must be positive", key="--rate", value=args.rate)
    wait_for = args.wait_matching_subscriptions
    if wait_for is None:
        wait_for = 1 if times is not None else 0
    from armsight.transport.zenoh.liveliness import EntityKind
    from armsight.wire import serialize

    payload = serialize(msg)
    with command_node(args, "topic_pub") as (session, node):
        pub = node.create_publisher(topic, ros_type.name, ros_type.type_hash)
        if wait_for > 0:
            deadline = None if args.max_wait_time_secs is None else time.monotonic() + args.max_wait_time_secs
            print(f"Waiting for at least {wait_for} matching subscription(s)...", flush=True)
            while not (pub.has_subscribers() and len(
                    session.graph(timeout=2.0, attempts=1).endpoints_of(topic, EntityKind.SUBSCRIPTION)) >= wait_for):
                if deadline is not None and time.monotonic() > deadline:
                    break
                time.sleep(0.05)
        print("publisher: beginning loop", flush=True)
        period = 1.0 / args.rate
        sent = 0
        next_at = time.monotonic()
        while times is None or sent < times:
            pub.publish(payload)
            sent += 1
            print(f"publishing #{sent}: {message_repr(msg)}\n", flush=True)
            if times is not None and sent >= times:
                break
            next_at += period
            time.sleep(max(0.0, next_at - time.monotonic()))
        time.sleep(FLUSH_S)
    return 0
