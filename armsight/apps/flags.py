"""Flags several apps share, and their validation into typed values (errors name the flag and the value)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from armsight.errors import ConfigError


def add_lab_config(parser: Any) -> None:
    parser.add_argument("--lab-config", type=Path, default=None,
                        help="lab_config.yaml (default: --config-dir's, else the vendor's defaults)")


def add_color(parser: Any, default: str = "red") -> None:
    parser.add_argument("--color", default=default, help=f"colour of lab_config.yaml (default {default})")
    add_lab_config(parser)


def config_file(args: argparse.Namespace, flag: str, filename: str) -> Path | None:
    """The file a flag names (it must exist), else ``--config-dir/filename`` when that exists, else None."""
    given = getattr(args, flag.lstrip("-").replace("-", "_"), None)
    if given is not None:
        path = Path(given)
        if not path.is_file():
            raise ConfigError("no such file", file=str(path), key=flag)
        return path
    folder = getattr(args, "config_dir", None)
    if folder is not None:
        if not Path(folder).is_dir():
            raise ConfigError("no such folder", key="--config-dir", value=str(folder))
        candidate = Path(folder) / filename
        if candidate.is_file():
            return candidate
    return None


def lab_config(args: argparse.Namespace) -> Any:
    from armsight.config.lab_config import load_lab_config

    return load_lab_config(config_file(args, "--lab-config", "lab_config.yaml"))


def floats(text: str, n: int, flag: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in str(text).split(","))
    except ValueError:
        raise ConfigError(f"expected {n} comma-separated numbers", key=flag, value=text) from None
    if len(values) != n:
        raise ConfigError(f"expected {n} comma-separated numbers", key=flag, value=text)
    return values


def ints(text: str, n: int, flag: str) -> tuple[int, ...]:
    values = floats(text, n, flag)
    if any(v != int(v) for v in values):
        raise ConfigError(f"expected {n} comma-separated integers", key=flag, value=text)
    return tuple(int(v) for v in values)
