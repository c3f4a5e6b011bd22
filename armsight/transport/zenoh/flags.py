"""The Zenoh session flags every command that joins a network takes, and opening a session from them.

``--connect`` and ``--listen`` (repeatable), ``--zenoh-mode`` and ``--ros-distro``; the domain comes from
``ROS_DOMAIN_ID``.
Shared by the ros2-style commands (``topic``, ``service``, ``node``) and by every command that opens a graph
with ``--transport zenoh`` (``run``, ``bringup``, ``replay``, the dashboard).
"""

from __future__ import annotations

import argparse
import time

from armsight.errors import ConfigError
from armsight.transport.zenoh import names
from armsight.transport.zenoh.config import DEFAULT_ROUTER_ENDPOINT, SESSION_MODES, SessionSettings

# How long a command waits for its first link before saying the router is unreachable.
CONNECT_WAIT_S = 5.0


def add_session_arguments(parser) -> None:
    """``--connect``, ``--listen``, ``--zenoh-mode`` and ``--ros-distro`` on ``parser`` (or an argument group)."""
    parser.add_argument(
        "--connect", action="append", default=None, metavar="ENDPOINT",
        help=f"the Zenoh router or peer to join, PROTOCOL/HOST:PORT (repeatable; default {DEFAULT_ROUTER_ENDPOINT})")
    parser.add_argument(
        "--listen", action="append", default=None, metavar="ENDPOINT",
        help="where this peer listens (repeatable; default tcp/127.0.0.1:0, loopback only)")
    parser.add_argument(
        "--zenoh-mode", default="peer", choices=SESSION_MODES,
        help="peer (default, as rmw_zenoh): learn the other peers from the router and talk to them directly, so "
             "a router restart loses nobody; client: everything through the router at --connect, no direct "
             "links and no --listen (peers that cannot reach each other's addresses: NAT, firewalls)")
    parser.add_argument(
        "--ros-distro", default=names.DEFAULT_DISTRO, choices=names.DISTROS,
        help=f"the ROS 2 distribution of the peers (humble: no type hash in keys; default {names.DEFAULT_DISTRO})")


def settings_from_args(args: argparse.Namespace) -> SessionSettings:
    return SessionSettings.from_flags(connect=getattr(args, "connect", None) or (),
                                      listen=getattr(args, "listen", None) or (),
                                      mode=getattr(args, "zenoh_mode", None) or "peer")


def open_session(settings: SessionSettings, distro: str = names.DEFAULT_DISTRO, wait_link: float | None = None):
    """A :class:`~armsight.transport.zenoh.session.ZenohSession` on ``settings`` in ``ROS_DOMAIN_ID``'s domain.

    A peer opens even when nothing answers at ``--connect`` (Zenoh retries in the background); with
    ``wait_link`` (seconds) this waits that long for a router or peer to appear and otherwise says, in one
    line, that none is reachable.
    """
    domain_id = names.domain_id_from_env()  # a bad ROS_DOMAIN_ID fails before anything opens
    from armsight.transport.zenoh.session import ZenohSession

    session = ZenohSession(settings, domain_id=domain_id, distro=distro)
    if wait_link is None:
        return session
    deadline = time.monotonic() + wait_link
    while not (session.routers() or session.peers()):
        if time.monotonic() > deadline:
            session.close()
            raise ConfigError(f"no Zenoh router or peer answers within {wait_link:g} s (is `armsight router` "
                              "or zenohd running there?)", key="--connect",
                              value=" ".join(str(e) for e in settings.connect))
        time.sleep(0.02)
    return session


def open_session_from_args(args: argparse.Namespace, wait_link: float | None = CONNECT_WAIT_S):
    """The session the flags in ``args`` describe (see :func:`open_session`)."""
    return open_session(settings_from_args(args), getattr(args, "ros_distro", names.DEFAULT_DISTRO), wait_link)
