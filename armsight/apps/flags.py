"""An app's flags come from its settings dataclass: one field, one flag (name, type, default and help from the
field), so no flag is written twice.

A field is a flag when made with :func:`flag`; :func:`derived` marks a field that the flags do not set
(filled by the settings' ``resolve`` hook, or fixed by the app). :func:`add_flags` adds a settings class's
flags to an argparse group; :func:`from_args` builds the settings back from the parsed namespace: each
flag's value (``parse`` turns composite text such as ``X,Y,Z,PITCH`` into a value, ``check`` rejects bad
ones; both raise :class:`~armsight.errors.ConfigError` naming the flag), then the class's
``resolve(ctx: FlagContext)`` hook, if it has one, for what needs more than one flag or a file (it returns
the finished settings). Code that needs no command line (``eval``) constructs the dataclass itself and calls
:func:`resolve`.

Shared flags are shared fields: :class:`LabFlags` (``--lab-config``) is a base class of the colour apps'
settings.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import typing
from collections.abc import Callable
from dataclasses import MISSING, dataclass
from pathlib import Path
from typing import Any, TypeVar

from armsight.errors import ConfigError
from armsight.validate import Number, check_number, warn

S = TypeVar("S")

_SCALARS = (int, float, str, Path)


def flag(default: Any = MISSING, help: str = "", *, default_factory: Any = MISSING, name: str | None = None,
         parse: Callable[[Any], Any] | None = None, check: Callable[[Any], str | None] | None = None,
         metavar: str | None = None, choices: tuple[Any, ...] | None = None, repeat: bool = False) -> Any:
    """A settings field that is a flag: ``--field-name`` unless ``name``; argparse's type from the field's
    annotation (int, float, str, Path, optionally ``| None``) unless ``parse`` takes the flag's text (a list
    of texts with ``repeat``: the flag may be given several times) to the field's value. ``check(value)``
    returns why a value is bad, or None."""
    meta = {"flag": True, "help": help, "name": name, "parse": parse, "check": check, "metavar": metavar,
            "choices": choices, "repeat": repeat}
    return dataclasses.field(default=default, default_factory=default_factory, metadata=meta)


def derived(default: Any = None, *, default_factory: Any = MISSING) -> Any:
    """A settings field no flag sets: filled by ``resolve`` (or left at its default by the app)."""
    return dataclasses.field(default=default if default_factory is MISSING else MISSING,
                             default_factory=default_factory, metadata={"flag": False})


@dataclass(frozen=True)
class FlagContext:
    """What settings may depend on besides their own flags: the run's ``--config-dir``, whether an arm is
    there (``--camera`` without a robot has none) and the robot profile."""

    config_dir: Path | None = None
    has_arm: bool = True
    profile: Any = None

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> FlagContext:
        no_arm = getattr(args, "camera", None) is not None and getattr(args, "robot", None) in (None, "none")
        return cls(getattr(args, "config_dir", None), not no_arm, getattr(args, "profile", None))


def option_name(f: dataclasses.Field) -> str:
    return f.metadata.get("name") or "--" + f.name.replace("_", "-")


def flag_of(settings: Any, field_name: str) -> str:
    """The option that sets ``field_name`` of ``settings`` (a subclass may rename it: ``--color``)."""
    for f in dataclasses.fields(settings):
        if f.name == field_name:
            return option_name(f) if f.metadata.get("flag") else "--" + field_name.replace("_", "-")
    raise KeyError(field_name)


def flag_fields(cls: type) -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(cls) if f.metadata.get("flag")]


def _scalar_type(cls: type, f: dataclasses.Field) -> type:
    hint = typing.get_type_hints(cls)[f.name]
    args = [a for a in typing.get_args(hint) if a is not type(None)] if typing.get_args(hint) else [hint]
    if len(args) == 1 and args[0] in _SCALARS:
        return args[0]
    raise TypeError(f"{cls.__name__}.{f.name}: a {hint} flag needs parse=")


def _default(f: dataclasses.Field) -> Any:
    return f.default_factory() if f.default_factory is not MISSING else f.default


def add_flags(parser: Any, cls: type) -> None:
    """Add every flag of the settings dataclass ``cls`` to ``parser`` (a parser or an argument group)."""
    for f in flag_fields(cls):
        m = f.metadata
        name = option_name(f)
        kw: dict[str, Any] = {"dest": f.name, "help": m["help"]}
        if m["choices"] is None:
            kw["metavar"] = m["metavar"] or name.lstrip("-").replace("-", "_").upper()
        if m["choices"] is not None:
            kw["choices"] = m["choices"]
        if m["repeat"]:
            kw.update(action="append", default=None)
        elif m["parse"] is not None:
            kw.update(default=None)  # not given: the field's default (already a value, not text)
        else:
            kind = _scalar_type(cls, f)
            kw.update(type=Number(kind, key=name) if kind in (int, float) else kind, default=_default(f))
        parser.add_argument(name, **kw)


def from_args(cls: type[S], args: argparse.Namespace, **fixed: Any) -> S:
    """The settings ``cls`` from parsed flags (``fixed``: fields set by the caller), resolved."""
    values: dict[str, Any] = {}
    for f in flag_fields(cls):
        m = f.metadata
        raw = getattr(args, f.name, None)
        if m["parse"] is not None:
            value = _default(f) if raw is None else m["parse"](raw)
        else:
            value = raw
        if m["check"] is not None:
            why = m["check"](value)
            if why is not None:
                raise ConfigError(why, key=option_name(f), value=value)
        values[f.name] = value
    return resolve(cls(**{**values, **fixed}), FlagContext.from_args(args))


def resolve(settings: S, ctx: FlagContext | None = None) -> S:
    """``settings`` finished by their class's ``resolve`` hook (unchanged when it has none)."""
    hook = getattr(settings, "resolve", None)
    return hook(ctx or FlagContext()) if hook is not None else settings


def parser_for(cls: type, prog: str | None = None) -> argparse.ArgumentParser:
    """A parser of ``cls``'s flags alone (an app's flags given on another command's line)."""
    parser = argparse.ArgumentParser(prog=prog)
    add_flags(parser, cls)
    return parser


# ---- shared flags and parsers ------------------------------------------------------------------------------

def config_file(given: Path | None, flag_name: str, filename: str, config_dir: Path | None) -> Path | None:
    """The file a flag names (it must exist), else ``config_dir/filename`` when that exists, else None."""
    if given is not None:
        path = Path(given)
        if not path.is_file():
            raise ConfigError("no such file", file=str(path), key=flag_name)
        return path
    if config_dir is not None:
        if not Path(config_dir).is_dir():
            raise ConfigError("no such folder", key="--config-dir", value=str(config_dir))
        candidate = Path(config_dir) / filename
        if candidate.is_file():
            return candidate
    return None


@dataclass(frozen=True)
class LabFlags:
    """``--lab-config``: the colour ranges (for settings that read lab_config.yaml)."""

    lab_config: Path | None = flag(None, "lab_config.yaml (default: --config-dir's, else the vendor's defaults)")
    unseen_warning: float = flag(10.0, "warn when a colour looked for has not been seen in this many seconds of "
                                 "frames (0: never warn)", metavar="SECONDS", check=lambda v: at_least(0)(v))

    def lab(self, ctx: FlagContext) -> Any:
        from armsight.config.lab_config import load_lab_config

        return load_lab_config(config_file(self.lab_config, "--lab-config", "lab_config.yaml", ctx.config_dir))

    def colour_range(self, ctx: FlagContext, name: str) -> Any:
        """``name``'s LabRange from the lab config, with a warning when no camera pixel can fall into it."""
        from armsight.config.plausibility import lab_warnings

        lab = self.lab(ctx)
        r = lab.get(name)
        for text in lab_warnings([r], lab.source):
            warn(text)
        return r


def floats(text: str, n: int, flag_name: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in str(text).split(","))
    except ValueError:
        raise ConfigError(f"expected {n} comma-separated numbers", key=flag_name, value=text) from None
    if len(values) != n:
        raise ConfigError(f"expected {n} comma-separated numbers", key=flag_name, value=text)
    for v in values:
        if not math.isfinite(v):
            raise ConfigError("every number must be finite", key=flag_name, value=text)
    return values


def ints(text: str, n: int, flag_name: str) -> tuple[int, ...]:
    values = floats(text, n, flag_name)
    if any(v != int(v) for v in values):
        raise ConfigError(f"expected {n} comma-separated integers", key=flag_name, value=text)
    return tuple(int(v) for v in values)


def at_least(lo: float, what: str | None = None) -> Callable[[Any], str | None]:
    """A ``check``: the value must be >= ``lo``."""
    def check(value: Any) -> str | None:
        try:
            check_number(value, lo=lo)
        except ConfigError:
            return what or f"must be a finite number, at least {lo:g}"
        return None
    return check
