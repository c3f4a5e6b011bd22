"""``--transport inprocess|zenoh``: what carries a run's graph, and the graph transport it becomes.

In process (the default) everything stays in one process and a simulated run is a pure function of its
inputs. ``zenoh`` puts the graph on rmw_zenoh (:class:`armsight.graph.zenoh_transport.ZenohTransport`):
its nodes, topics and services are seen by ``armsight topic|service|node`` and by ROS 2 tools, and
``armsight bringup`` and ``armsight run APP --robot remote`` split one run over two machines. The session
flags are :mod:`armsight.transport.zenoh.flags`' (``--connect``, ``--listen``, ``--ros-distro``;
``ROS_DOMAIN_ID``).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

from armsight.errors import ConfigError
from armsight.transport.zenoh import flags, names
from armsight.transport.zenoh.config import SessionSettings

TRANSPORTS = ("inprocess", "zenoh")


@dataclass(frozen=True)
class TransportOptions:
    kind: str = "inprocess"
    settings: SessionSettings | None = None  # with zenoh: where the session connects and listens
    ros_distro: str = names.DEFAULT_DISTRO

    @property
    def zenoh(self) -> bool:
        return self.kind == "zenoh"


def add_transport_arguments(parser: Any, session_flags: bool = True) -> None:
    """``--transport`` and (unless the command has them already) the Zenoh session flags, in their own group."""
    group = parser.add_argument_group("transport") if hasattr(parser, "add_argument_group") else parser
    group.add_argument("--transport", default="inprocess", choices=TRANSPORTS,
                       help="what carries the graph: inprocess (default) or zenoh (rmw_zenoh: other processes, "
                            "other machines and ROS 2 nodes see its topics and services)")
    if session_flags:
        flags.add_session_arguments(group)


def transport_options(args: argparse.Namespace) -> TransportOptions:
    """From the parsed flags (the session flags count only with ``--transport zenoh``; ``--robot ros2`` has
    its own use for them)."""
    kind = getattr(args, "transport", "inprocess") or "inprocess"
    if kind not in TRANSPORTS:
        raise ConfigError(f"a transport is one of {', '.join(TRANSPORTS)}", key="--transport", value=kind)
    if kind != "zenoh":
        return TransportOptions()
    names.domain_id_from_env()  # a bad ROS_DOMAIN_ID is refused before anything opens
    return TransportOptions("zenoh", flags.settings_from_args(args),
                            getattr(args, "ros_distro", names.DEFAULT_DISTRO))


def open_session(options: TransportOptions, wait_link: float | None = None):
    if not options.zenoh:
        raise ConfigError("this needs --transport zenoh", key="--transport", value=options.kind)
    return flags.open_session(options.settings or SessionSettings(), options.ros_distro, wait_link)


def open_transport(options: TransportOptions | None, session: Any = None):
    """The graph's transport for ``options``: None (the graph's own in-process default) or a Zenoh transport
    on ``session`` (opened here when not given; the transport closes it with the graph)."""
    if options is None or not options.zenoh:
        return None
    from armsight.graph.zenoh_transport import ZenohTransport

    return ZenohTransport(session if session is not None else open_session(options))
