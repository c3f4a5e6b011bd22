"""call a service with a request given as YAML and print the response, like ``ros2 service call``"""

from __future__ import annotations

import argparse
import time

from armsight.cli._ros2 import add_session_arguments, command_node, message_repr, typed_values
from armsight.errors import ConfigError

DEFAULT_TIMEOUT_S = 10.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("service", help="a service name, e.g. /color_sorting/enable_sorting")
    parser.add_argument("type", help="its type, e.g. std_srvs/srv/SetBool")
    parser.add_argument("values", nargs="?", default="", help="the request as YAML, e.g. '{data: false}'")
    add_session_arguments(parser)
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S, metavar="S",
                        help=f"how long to wait for the server and for its reply (default {DEFAULT_TIMEOUT_S:g} s)")


def main(args: argparse.Namespace) -> int:
    from armsight.cli.topic_echo import echo_text
    from armsight.transport.zenoh.session import ServiceError
    from armsight.wire import deserialize, serialize

    name, ros_type, request = typed_values(args.service, "service", args.type, args.values)
    srv = ros_type.service_class
    if not args.timeout > 0:
        raise ConfigError("--timeout must be positive", key="--timeout", value=args.timeout)
    with command_node(args, "service_call") as (_, node):
        client = node.create_client(name, ros_type.name, ros_type.type_hash, timeout=args.timeout)
        deadline = time.monotonic() + args.timeout
        if not client.service_is_ready():
            print("waiting for service to become available...", flush=True)
        while not client.service_is_ready():
            if time.monotonic() > deadline:
                raise ConfigError(f"no server of {ros_type.name} answers within {args.timeout:g} s",
                                  key="service", value=name)
            time.sleep(0.02)
        print(f"requester: making request: {message_repr(request)}\n", flush=True)
        try:
            reply = client.call(serialize(request))
        except ServiceError as exc:
            raise ConfigError(str(exc), key="service", value=name) from None
        response = deserialize(reply.payload, srv.Response.TYPE_NAME)
        print("response:")
        print(echo_text(response), end="", flush=True)
    return 0
