"""What the ros2-style commands (``topic``, ``service``, ``node``) share: the session flags, opening a
session that has really reached a router or peer, and ROS 2 types by name through armsight.wire."""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from armsight.errors import ConfigError
from armsight.transport.zenoh import flags, names
from armsight.transport.zenoh.flags import CONNECT_WAIT_S

# The session flags and the session they open are shared with every command that opens a graph over Zenoh.
add_session_arguments = flags.add_session_arguments


def session_options(args: argparse.Namespace):
    """The session flags' :class:`SessionOptions` (``ROS_DOMAIN_ID`` read and checked now, before anything opens)."""
    from armsight.transport.zenoh.config import SessionOptions

    return SessionOptions(flags.settings_from_args(args), names.domain_id_from_env(), args.ros_distro)


def open_session(args: argparse.Namespace):
    """A :class:`ZenohSession` on the flags' endpoints and ``ROS_DOMAIN_ID``, once it has a link."""
    return flags.open_session_from_args(args, wait_link=CONNECT_WAIT_S)


@dataclass(frozen=True)
class RosType:
    """A message or service type known to armsight.wire, with the hash chunk its keys carry."""

    name: str
    is_service: bool
    type_hash: str  # RIHS01 (a Humble session puts its placeholder in the key itself)

    @property
    def message_class(self):
        from armsight.wire import message_class

        return message_class(self.name)

    @property
    def service_class(self):
        from armsight.wire import service_class

        return service_class(self.name)


def resolve_type(name: str, want_service: bool) -> RosType:
    """``std_msgs/msg/String`` or ``std_srvs/srv/SetBool``; anything else is a one-line ConfigError."""
    from armsight.wire import message_names, service_names, type_hash

    kind = "service" if want_service else "message"
    known = service_names() if want_service else [n for n in message_names() if "/msg/" in n]
    if name not in known:
        shown = ", ".join(known) if len(known) <= 8 else f"{len(known)}, from armsight.wire.{kind}_names()"
        raise ConfigError(f"unknown {kind} type (armsight knows {shown})", key="type", value=name)
    return RosType(name, want_service, type_hash(name))


def check_name(name: str, what: str) -> str:
    """A topic or service name as the user typed it: fully qualified, a leading ``/`` added if missing."""
    full = name if name.startswith("/") else "/" + name
    return names.check_full_name(full, what)


# Just after a session opens, while it links to the other peers the router told it of, a liveliness get
# may answer with nothing at all; so a listing is the union of several gets spread over this long, and of
# at least this many (on a loaded machine one get can take the whole window).
GRAPH_SETTLE_S = 0.5
GRAPH_MIN_GETS = 3
WAIT_NOTE_AFTER_S = 1.0  # a topic not seen by then is said to be waited for
GRAPH_GET_EVERY_S = 0.1


def graph_now(session, timeout: float = 2.0):
    """The domain's graph from liveliness gets, without this session's own entities."""
    from armsight.transport.zenoh.discovery import GraphView

    view = GraphView()
    deadline = time.monotonic() + GRAPH_SETTLE_S
    gets = 0
    while True:
        got = session.graph(timeout=timeout, attempts=1)
        gets += 1
        view.nodes.update(got.nodes)
        view.endpoints.update(got.endpoints)
        if time.monotonic() >= deadline and gets >= GRAPH_MIN_GETS:
            break
        time.sleep(GRAPH_GET_EVERY_S)
    view.nodes = {k: n for k, n in view.nodes.items() if n.zid != session.zid}
    view.endpoints = {k: e for k, e in view.endpoints.items() if e.node.zid != session.zid}
    return view


def wait_topic_endpoint(session, topic: str, timeout: float | None):
    """A publisher of the topic (or, failing that, a subscription), as its token describes it (type, QoS),
    waiting for one to appear (``timeout`` None: as long as it takes, as ``ros2 topic echo`` does)."""
    import sys

    from armsight.transport.zenoh.liveliness import EntityKind

    started = time.monotonic()
    deadline = None if timeout is None else time.monotonic() + timeout
    warned = False
    # Gets, not a watcher: a watcher's one history query may come back empty just after the session opens.
    while True:
        view = session.graph(timeout=2.0, attempts=1)
        for kind in (EntityKind.PUBLISHER, EntityKind.SUBSCRIPTION):
            endpoints = [e for e in view.endpoints_of(topic, kind) if e.node.zid != session.zid]
            types = sorted({e.ros_type for e in endpoints})
            if len(types) > 1:
                raise ConfigError(f"{topic} has more than one type ({', '.join(types)}): give the type",
                                  key="topic", value=topic)
            if endpoints:
                return endpoints[0]
        if deadline is not None and time.monotonic() > deadline:
            raise ConfigError(f"no publisher or subscription on {topic} within {timeout:g} s", key="topic",
                              value=topic)
        if not warned and time.monotonic() > started + WAIT_NOTE_AFTER_S:
            print(f"waiting for {topic} to appear (give its type to start at once)", file=sys.stderr,
                  flush=True)
            warned = True
        time.sleep(GRAPH_GET_EVERY_S)


def parse_values(text: str, cls, what: str):
    """A message of ``cls`` from the YAML the user typed (``'{data: false}'``; empty: every default)."""
    import yaml

    from armsight.wire.convert import from_dict

    try:
        values = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0]
        raise ConfigError(f"not YAML: {first}", key=what, value=text) from None
    return from_dict(cls, values, cls.TYPE_NAME)


def message_repr(msg, array_limit: int = 16) -> str:
    """One line as rclpy's repr prints a message: ``std_srvs.srv.SetBool_Request(data=False)``."""
    from armsight.wire.convert import to_dict

    fields = ", ".join(f"{k}={v!r}" for k, v in to_dict(msg, array_limit).items())
    return f"{msg.TYPE_NAME.replace('/', '.')}({fields})"


def read_graph(args: argparse.Namespace):
    """The domain's graph as a listing command shows it (a session opened for it, then closed)."""
    session = open_session(args)
    try:
        return graph_now(session)
    finally:
        session.close()


def print_names_and_types(names_and_types: dict[str, list[str]], show_types: bool) -> None:
    for name, types in names_and_types.items():
        print(f"{name} [{', '.join(types)}]" if show_types else name)


@contextmanager
def command_node(args: argparse.Namespace, command: str) -> Iterator[tuple[Any, Any]]:
    """A linked session and a node named after the command and this process (``armsight_topic_pub_123``),
    both closed afterwards."""
    session = open_session(args)
    try:
        yield session, session.create_node(f"armsight_{command}_{os.getpid()}")
    finally:
        session.close()


def typed_values(name: str, what: str, type_name: str, values: str) -> tuple[str, RosType, Any]:
    """A topic's or service's name, its type and the message (a service's request) from the YAML typed."""
    full = check_name(name, what)
    ros_type = resolve_type(type_name, want_service=what == "service")
    cls = ros_type.service_class.Request if ros_type.is_service else ros_type.message_class
    return full, ros_type, parse_values(values, cls, "values")
