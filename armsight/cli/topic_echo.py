"""print a topic's messages as YAML, ``---`` after each, like ``ros2 topic echo`` (images summarised)"""

from __future__ import annotations

import argparse
import os
import re

from armsight.cli._ros2 import add_session_arguments, open_session
from armsight.cli._subscribe import TopicReader, add_topic_arguments

# Byte arrays longer than this print as their length (an image's pixels), as ros2 prints long arrays.
ARRAY_LIMIT = 128
_BYTES_SUMMARY = re.compile(r"<sequence type: (?:uint8|octet), length: (\d+)>")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_topic_arguments(parser)
    add_session_arguments(parser)
    parser.add_argument("--once", action="store_true", help="print the first message and exit")
    parser.add_argument("--count", type=int, default=None, metavar="N", help="print N messages and exit")


def echo_text(msg) -> str:
    """One message as ``topic echo`` prints it: YAML, a byte array longer than :data:`ARRAY_LIMIT` as
    ``<921600 bytes>``, other long arrays as ros2's ``<sequence type: ...>`` summary."""
    from armsight.wire.convert import to_yaml

    return _BYTES_SUMMARY.sub(r"<\1 bytes>", to_yaml(msg, ARRAY_LIMIT))


def main(args: argparse.Namespace) -> int:
    import sys

    from armsight.errors import ConfigError
    from armsight.wire import WireError, deserialize

    count = 1 if args.once else args.count
    if count is not None and count < 1:
        raise ConfigError("--count must be at least 1", key="--count", value=count)
    session = open_session(args)
    try:
        reader = TopicReader(session, args, f"armsight_topic_echo_{os.getpid()}", depth=10)
        printed = 0
        for received in reader.messages():
            try:
                msg = deserialize(received.payload, reader.type.name)
            except WireError as exc:  # a peer's bad bytes: said, skipped, not the end of the echo
                print(f"armsight: skipped a message that is not a {reader.type.name}: {exc}", file=sys.stderr)
                continue
            print(echo_text(msg) + "---", flush=True)
            printed += 1
            if count is not None and printed >= count:
                break
    finally:
        session.close()
    return 0
