"""Zenoh session and router settings, and the Zenoh configuration they become.

A session is a peer with multicast scouting off (as rmw_zenoh's default session): it finds other peers
through a router's gossip and then talks to them directly, so losing the router loses none of them. A
client (``--zenoh-mode client``) instead sends everything through the router it connects to and listens
nowhere: where peers cannot reach each other's addresses, or when one link must carry all of a process's
traffic (its loss is then the loss of everything, which the fault tests rely on). Everything binds to
loopback unless asked:
a peer listens on ``tcp/127.0.0.1:0`` (an ephemeral port) and connects to a router on
``tcp/127.0.0.1:7447``; a router listens on ``tcp/127.0.0.1:7447``.
"""

from __future__ import annotations

import ipaddress
import json
import re
import signal
from dataclasses import dataclass

from armsight.errors import ConfigError
from armsight.transport.zenoh.names import DEFAULT_DISTRO

DEFAULT_ROUTER_PORT = 7447
DEFAULT_ROUTER_ENDPOINT = f"tcp/127.0.0.1:{DEFAULT_ROUTER_PORT}"
DEFAULT_PEER_LISTEN = "tcp/127.0.0.1:0"
MODES = ("peer", "client", "router")
SESSION_MODES = ("peer", "client")  # what --zenoh-mode offers (a router is `armsight router`)

_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic)/(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


@dataclass(frozen=True)
class Endpoint:
    protocol: str
    host: str
    port: int

    @classmethod
    def parse(cls, text: str, key: str = "--connect") -> Endpoint:
        m = _ENDPOINT.match(text.strip())
        if not m or int(m.group(3)) > 65535:
            raise ConfigError("a Zenoh endpoint is PROTOCOL/HOST:PORT like tcp/127.0.0.1:7447", key=key,
                              value=text)
        return cls(m.group(1), m.group(2), int(m.group(3)))

    def __str__(self) -> str:
        return f"{self.protocol}/{self.host}:{self.port}"

    @property
    def is_loopback(self) -> bool:
        if self.host == "localhost":
            return True
        try:
            return ipaddress.ip_address(self.host.strip("[]")).is_loopback
        except ValueError:
            return False  # a host name: whatever it resolves to, it is not promised to be loopback


def parse_endpoints(texts, key: str) -> tuple[Endpoint, ...]:
    return tuple(Endpoint.parse(t, key) for t in texts)


@dataclass(frozen=True)
class SessionSettings:
    """How a session joins the network; the fields are the ``--transport zenoh`` flags' values."""

    mode: str = "peer"
    connect: tuple[Endpoint, ...] = (Endpoint.parse(DEFAULT_ROUTER_ENDPOINT),)
    listen: tuple[Endpoint, ...] = (Endpoint.parse(DEFAULT_PEER_LISTEN),)
    # Peers learn each other's listen endpoints from the router and connect directly (rmw_zenoh's default).
    gossip: bool = True

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ConfigError(f"a Zenoh mode is one of {', '.join(MODES)}", key="mode", value=self.mode)

    @classmethod
    def from_flags(cls, connect=(), listen=(), mode: str = "peer") -> SessionSettings:
        """From ``--connect``/``--listen`` values (each repeatable) and ``--zenoh-mode``; empty lists keep
        the defaults. A client listens nowhere (everything goes through the router it connects to)."""
        if mode not in SESSION_MODES:
            raise ConfigError(f"--zenoh-mode is one of {', '.join(SESSION_MODES)}", key="--zenoh-mode", value=mode)
        if mode == "client":
            if listen:
                raise ConfigError("a Zenoh client listens nowhere (everything goes through the router at "
                                  "--connect): drop --listen or use --zenoh-mode peer", key="--listen",
                                  value=" ".join(listen))
            return cls(mode=mode, connect=parse_endpoints(connect, "--connect") if connect else cls.connect,
                       listen=(), gossip=False)
        return cls(
            mode=mode,
            connect=parse_endpoints(connect, "--connect") if connect else cls.connect,
            listen=parse_endpoints(listen, "--listen") if listen else cls.listen,
        )

    @property
    def loopback_only(self) -> bool:
        return all(e.is_loopback for e in (*self.connect, *self.listen))

    def to_json5(self) -> dict[str, str]:
        """Zenoh configuration as ``{path: json value}``, each for ``Config.insert_json5``."""
        return {
            "mode": json.dumps(self.mode),
            "connect/endpoints": json.dumps([str(e) for e in self.connect]),
            "listen/endpoints": json.dumps([str(e) for e in self.listen]),
            "scouting/multicast/enabled": "false",
            "scouting/gossip/enabled": json.dumps(self.gossip),
            # As rmw_zenoh's sessions: samples carry Zenoh timestamps, which the late-joiner cache of
            # transient-local publishers needs.
            "timestamping/enabled": "true",
        }


@dataclass(frozen=True)
class SessionOptions:
    """What the session flags choose: how to join (``--connect``/``--listen``), the ROS domain
    (``ROS_DOMAIN_ID``; None: read it when the session opens) and the ROS 2 distribution (``--ros-distro``)."""

    settings: SessionSettings = SessionSettings()
    domain_id: int | None = None
    distro: str = DEFAULT_DISTRO


def router_settings(listen=()) -> SessionSettings:
    """A router: listens where told (loopback by default), connects nowhere, no multicast."""
    endpoints = parse_endpoints(listen, "--listen") if listen else (Endpoint.parse(DEFAULT_ROUTER_ENDPOINT),)
    return SessionSettings(mode="router", connect=(), listen=endpoints)


def zenoh_config(settings: SessionSettings, extra: dict[str, str] | None = None):
    """The ``zenoh.Config`` for ``settings`` plus ``extra`` ``{path: json5}`` (imports the Zenoh package)."""
    import zenoh

    config = zenoh.Config()
    for path, value in {**settings.to_json5(), **(extra or {})}.items():
        config.insert_json5(path, value)
    return config


# The signals the CLI turns into a clean stop (SIGINT: 130, SIGTERM: 143).
_STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM})


class _stop_signals_held:
    """SIGINT and SIGTERM blocked in this thread while Zenoh starts its runtime threads, which inherit the mask,
    so that the kernel delivers a kill to a Python thread. Taken by a Zenoh thread, a signal is only noted for
    Python's handler, and a main thread asleep in ``time.sleep`` is not woken to run it: ``armsight router``
    ignored SIGTERM about once in 25 times on a loaded machine."""

    def __enter__(self) -> None:
        self._before = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)

    def __exit__(self, *_exc: object) -> None:
        signal.pthread_sigmask(signal.SIG_SETMASK, self._before)


def open_zenoh(settings: SessionSettings, extra: dict[str, str] | None = None):
    """A ``zenoh.Session``; a port in use or an address not on this machine is a one-line ConfigError."""
    import zenoh

    config = zenoh_config(settings, extra)
    try:
        with _stop_signals_held():
            return zenoh.open(config)
    except zenoh.ZError as exc:
        # Zenoh's message ends with Rust source locations, of no use to whoever typed the flag.
        reason = re.sub(r"\s+at /[^\s\]]+", "", str(exc)).strip()
        raise ConfigError(f"cannot open the Zenoh {settings.mode}: {reason}", key="--listen",
                          value=" ".join(str(e) for e in settings.listen)) from None
