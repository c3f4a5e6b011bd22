"""``armsight run APP --dashboard``: the flags, the token rule, and the hook that starts the server once the
run's graph and app exist (and stops it when the run ends)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

from armsight.errors import ConfigError

LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")


def add_dashboard_arguments(parser: argparse.ArgumentParser | Any) -> None:
    group = parser.add_argument_group("dashboard")
    group.add_argument("--dashboard", action="store_true", help="serve a live dashboard of the run in a browser")
    group.add_argument("--host", default="127.0.0.1",
                       help="address the dashboard listens on (default 127.0.0.1; any other needs a token)")
    group.add_argument("--port", type=int, default=8080, help="the dashboard's port (0: any free one)")
    group.add_argument("--token", default=None,
                       help="the token every request must carry (generated and printed when another --host "
                            "is given without one)")
    group.add_argument("--fast", action="store_true",
                       help="with --dashboard or --transport zenoh under the simulator: run as fast as it goes, "
                            "not at real-time pace")


def dashboard_token(host: str, token: str | None) -> str | None:
    """The token to require: the one given; a fresh one for a non-local host; None on 127.0.0.1 alone."""
    from armsight.web.server import new_token

    if token is not None and not token.strip():
        raise ConfigError("an empty token protects nothing", key="--token", value=token)
    if token is None and host not in LOCAL_HOSTS:
        return new_token()
    return token


def check_port(port: int) -> None:
    if not 0 <= port <= 65535:
        raise ConfigError("must be a port number (0-65535)", key="--port", value=port)


def lab_config_files(lab_config: Path | None, config_dir: Path | None) -> tuple[Path | None, Path]:
    """The lab_config.yaml a run reads (None: the shipped defaults) and where the dashboard's tuner saves."""
    from armsight.web.lab_tuner import save_path

    read = Path(lab_config) if lab_config is not None else None
    if read is None and config_dir is not None and (Path(config_dir) / "lab_config.yaml").is_file():
        read = Path(config_dir) / "lab_config.yaml"
    return read, save_path(read, config_dir)


def attach_dashboard(host: str, port: int, token: str | None, labels: tuple[str, ...] = (),
                     out: TextIO | None = None, lab_config: Path | None = None, config_dir: Path | None = None
                     ) -> Callable[..., Callable[[], None]]:
    """The RunOptions.attach hook: a bridge on the run's graph, the server started, its address printed.
    ``lab_config``/``config_dir``: the run's flags, which say what the LAB tuner starts from and saves to."""
    from armsight.config.lab_config import load_lab_config
    from armsight.web.bridge import GraphBridge
    from armsight.web.server import DashboardServer

    stream = out or sys.stderr
    read, save_to = lab_config_files(lab_config, config_dir)
    lab = load_lab_config(read)  # what the app read too (a bad file was refused before the run began)

    def attach(graph: Any, app: Any, sim: Any = None) -> Callable[[], None]:
        bridge = GraphBridge(graph, app, labels=labels, sim=sim, lab=lab, lab_path=save_to)
        server = DashboardServer(bridge, host=host, port=port, token=token).start()
        print(f"armsight: dashboard at {server.url}", file=stream, flush=True)
        if token is not None:
            print(f"armsight: dashboard token: {token}", file=stream, flush=True)
        return server.stop

    return attach
