"""Checks every command shares, so that bad input is refused once, the same way, before anything opens:
numeric flags (finite, in range) and output paths (a folder that can be written, a file whose folder can).

Each check raises :class:`~armsight.errors.ConfigError` naming the flag; the CLI prints it in one line and
exits 2. :class:`Number` is an argparse ``type``: :func:`bind_numbers` gives it the flag's name and turns
every plain ``type=float``/``type=int`` flag of a parser into a finite-checked one.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from armsight.errors import ConfigError


def check_number(value: Any, key: str | None = None, *, integer: bool = False, lo: float | None = None,
                 above: float | None = None, hi: float | None = None) -> Any:
    """``value`` if it is a finite number (an integer with ``integer``) within ``lo <= value``, ``value >
    above`` and ``value <= hi``; else a ConfigError naming ``key``."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError("expected a number", key=key, value=value)
    if not math.isfinite(value):
        raise ConfigError("must be a finite number", key=key, value=value)
    if integer and value != int(value):
        raise ConfigError("expected an integer", key=key, value=value)
    if above is not None and not value > above:
        raise ConfigError(f"must be greater than {above:g}", key=key, value=value)
    if lo is not None and value < lo:
        raise ConfigError(f"must be at least {lo:g}", key=key, value=value)
    if hi is not None and value > hi:
        raise ConfigError(f"must be at most {hi:g}", key=key, value=value)
    return value


def range_text(lo: float | None = None, above: float | None = None, hi: float | None = None) -> str:
    parts = []
    if above is not None:
        parts.append(f"> {above:g}")
    if lo is not None:
        parts.append(f">= {lo:g}")
    if hi is not None:
        parts.append(f"<= {hi:g}")
    return " and ".join(parts)


@dataclass(frozen=True)
class Number:
    """An argparse ``type``: text -> a finite int or float in range, else a ConfigError naming the flag."""

    kind: type = float
    lo: float | None = None
    above: float | None = None
    hi: float | None = None
    key: str | None = None

    def named(self, key: str) -> Number:
        return replace(self, key=key)

    def __call__(self, text: str) -> Any:
        try:
            value = float(text)
        except (TypeError, ValueError):
            word = "an integer" if self.kind is int else "a number"
            raise ConfigError(f"expected {word}", key=self.key, value=text) from None
        if self.kind is int and math.isfinite(value) and value == int(value):
            value = int(value)
        check_number(value, self.key, integer=self.kind is int, lo=self.lo, above=self.above, hi=self.hi)
        return value

    @property
    def __name__(self) -> str:  # argparse names the type in some messages
        return self.kind.__name__


def positive(kind: type = float) -> Number:
    return Number(kind, above=0)


def non_negative(kind: type = float) -> Number:
    return Number(kind, lo=0)


# argparse takes "-0.15,0,0.05,80" for an unknown option; a number, or a list of them, starting with "-" is a
# value here (no flag of ours looks like a number).
NEGATIVE_VALUES = re.compile(r"^-[\d.]+([eE][-+]?\d+)?(,[-+]?[\d.]+([eE][-+]?\d+)?)*$")


def _parsers(parser: argparse.ArgumentParser):
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _parsers(sub)


def _actions(parser: argparse.ArgumentParser):
    for action in parser._actions:
        yield action
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _actions(sub)


def bind_numbers(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Every numeric flag of ``parser`` (and its subparsers) checked by :class:`Number` under its own name:
    a plain ``type=float``/``int`` becomes a finite-only Number (``nan``, ``inf`` refused). Negative
    numbers and number lists are values without ``=`` (``--target -0.15,0,0.05,80``)."""
    for p in _parsers(parser):
        p._negative_number_matcher = NEGATIVE_VALUES  # argparse has no public switch for this
    for action in _actions(parser):
        if not action.option_strings:
            continue
        key = max(action.option_strings, key=len)
        if action.type in (float, int):
            action.type = Number(action.type, key=key)
        elif isinstance(action.type, Number | OutputPath) and action.type.key is None:
            action.type = action.type.named(key)
    return parser


# ---- output paths ------------------------------------------------------------------------------------------

def _creatable_dir(path: Path, key: str) -> None:
    """``path`` is a folder, or could be made one: its nearest existing ancestor is a folder we can write in.
    Nothing is left behind: a folder the run will make is made when the run writes."""
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise ConfigError(f"{probe} is a file, not a folder", key=key, value=str(path))
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ConfigError(f"folder {probe} is not writable", key=key, value=str(path))
    # Writable by mode bits is not enough (root, read-only mounts, /proc): try it.
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".armsight-write-test-", dir=probe))
    except OSError as exc:
        where = "create the folder" if probe != path else f"write in folder {probe}"
        raise ConfigError(f"cannot {where}: {exc.strerror or exc}", key=key, value=str(path)) from None


def output_dir(path: Path | str | None, key: str) -> Path | None:
    """Check an output folder before any work: a folder where files can be written, or one that can be
    created. Returns it as a Path (None stays None)."""
    if path is None:
        return None
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError("is an existing file, not a folder", key=key, value=str(path))
    _creatable_dir(path, key)
    return path


def output_file(path: Path | str | None, key: str) -> Path | None:
    """Check an output file's path before any work: not a folder, not an unwritable file, in a folder that
    exists or can be created and is writable. Returns it as a Path (None stays None)."""
    if path is None:
        return None
    path = Path(path)
    if path.is_dir():
        raise ConfigError("is a folder; a file name is needed", key=key, value=str(path))
    if path.exists() and not os.access(path, os.W_OK):
        raise ConfigError("the file exists and is not writable", key=key, value=str(path))
    if path.parent.exists() and not path.parent.is_dir():
        raise ConfigError(f"its folder {path.parent} is a file", key=key, value=str(path))
    output_dir(path.parent if str(path.parent) else Path("."), key)
    return path


@dataclass(frozen=True)
class OutputPath:
    """An argparse ``type`` for an output: ``folder=True`` a folder (:func:`output_dir`), else a file
    (:func:`output_file`); checked while the flags are parsed, so before any world opens."""

    folder: bool = False
    key: str | None = None

    def named(self, key: str) -> OutputPath:
        return replace(self, key=key)

    def __call__(self, text: str) -> Path:
        check = output_dir if self.folder else output_file
        return check(text, self.key or "output")  # type: ignore[return-value]


OUT_DIR = OutputPath(folder=True)
OUT_FILE = OutputPath(folder=False)


_warned: set[str] = set()


def warn(text: str) -> None:
    """One ``armsight: warning:`` line on stderr, once per text (a config read twice warns once)."""
    if text in _warned:
        return
    _warned.add(text)
    print(f"armsight: warning: {text}", file=sys.stderr, flush=True)
