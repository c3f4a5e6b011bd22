"""Message and service classes by ROS 2 name, and the ``.msg``/``.srv`` text they are made from.

The definitions ship in ``armsight/wire/interfaces/<package>/<msg|srv>/<Name>.<msg|srv>`` and are parsed once.
A class is a dataclass whose fields are the definition's fields in order (checked when it is registered, so a
class cannot drift from its text); constants become class attributes, as in rclpy.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np

from armsight.errors import ConfigError
from armsight.wire.idl import MessageSpec, ServiceSpec, check_message_name, parse_message, parse_service

INTERFACES_DIR = Path(__file__).parent / "interfaces"
# modules holding the classes, imported on the first look-up by name
CLASS_MODULES = (
    "builtin_interfaces", "std_msgs", "sensor_msgs", "std_srvs", "rcl_interfaces", "rosgraph_msgs",
    "service_msgs", "servo_controller_msgs", "kinematics_msgs", "ros_robot_controller_msgs", "armsight_msgs",
)


def _values_equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray | bytes | bytearray | memoryview) or isinstance(b, np.ndarray | bytes | bytearray
                                                                                   | memoryview):
        x = np.frombuffer(a, np.uint8) if isinstance(a, bytes | bytearray | memoryview) else np.asarray(a)
        y = np.frombuffer(b, np.uint8) if isinstance(b, bytes | bytearray | memoryview) else np.asarray(b)
        if x.size != y.size:
            return False
        x, y = x.reshape(-1), y.reshape(-1)
        if x.dtype.kind == "f" or y.dtype.kind == "f":
            return bool(np.array_equal(x, y, equal_nan=True))
        return bool(np.array_equal(x, y))
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_values_equal(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


class Message:
    """Base of every message class: its ROS 2 name, its spec, and equality that understands arrays (values
    compare element by element whatever their container: a list, a numpy array, bytes; NaN equals NaN)."""

    TYPE_NAME: ClassVar[str] = ""
    SPEC: ClassVar[MessageSpec]

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(_values_equal(getattr(self, f.name), getattr(other, f.name)) for f in dataclasses.fields(self))

    __hash__ = None  # type: ignore[assignment]  # mutable, like rclpy's messages


class Service:
    """Base of every service class: ``Request`` and ``Response`` message classes, as rclpy's types have."""

    TYPE_NAME: ClassVar[str] = ""
    SPEC: ClassVar[ServiceSpec]
    Request: ClassVar[type[Message]]
    Response: ClassVar[type[Message]]


_MESSAGES: dict[str, type[Message]] = {}
_SERVICES: dict[str, type[Service]] = {}


def definition_path(name: str) -> Path:
    pkg, kind, type_name = name.split("/")
    return INTERFACES_DIR / pkg / kind / f"{type_name}.{kind}"


@functools.cache
def definition_text(name: str) -> str:
    """The shipped ``.msg``/``.srv`` text of ``pkg/msg/Name`` or ``pkg/srv/Name``."""
    path = definition_path(name)
    if not path.is_file():
        raise ConfigError(f"no definition of {name} in armsight's interfaces", file=str(path))
    return path.read_text(encoding="utf-8")


@functools.cache
def service_spec(name: str) -> ServiceSpec:
    return parse_service(name, definition_text(name))


@functools.cache
def message_spec(name: str) -> MessageSpec:
    """The spec of ``pkg/msg/Name``, or of a service's ``pkg/srv/Name_Request`` / ``pkg/srv/Name_Response``."""
    pkg, kind, type_name = (name.split("/") + ["", ""])[:3]
    if kind == "srv":
        for suffix in ("_Request", "_Response"):
            if type_name.endswith(suffix):
                spec = service_spec(f"{pkg}/srv/{type_name[: -len(suffix)]}")
                return spec.request if suffix == "_Request" else spec.response
        raise ConfigError(f"{name}: a service's message ends in _Request or _Response")
    check_message_name(name)
    return parse_message(name, definition_text(name))


def _check_fields(cls: type, spec: MessageSpec) -> None:
    names = [f.name for f in dataclasses.fields(cls)]
    want = [f.name for f in spec.fields]
    if names != want:
        raise TypeError(f"{cls.__qualname__} has fields {names}, {spec.name} defines {want}")


M = TypeVar("M", bound=type[Message])
S = TypeVar("S", bound=type[Service])


def _register_message(cls: type[Message], name: str, spec: MessageSpec) -> None:
    if not dataclasses.is_dataclass(cls) or not issubclass(cls, Message):
        raise TypeError(f"{cls.__qualname__}: a message class is a dataclass deriving from Message")
    _check_fields(cls, spec)
    cls.TYPE_NAME = name
    cls.SPEC = spec
    for c in spec.constants:
        setattr(cls, c.name, c.value)
    _MESSAGES[name] = cls


def message(name: str) -> Callable[[M], M]:
    """Class decorator: ``cls`` is the message ``name`` (``pkg/msg/Name``)."""

    def register(cls: M) -> M:
        _register_message(cls, name, message_spec(name))
        return cls

    return register


def service(name: str) -> Callable[[S], S]:
    """Class decorator: ``cls`` is the service ``name`` (``pkg/srv/Name``), with nested ``Request`` and
    ``Response`` message dataclasses."""

    def register(cls: S) -> S:
        spec = service_spec(name)
        _register_message(cls.Request, spec.request.name, spec.request)
        _register_message(cls.Response, spec.response.name, spec.response)
        cls.TYPE_NAME = name
        cls.SPEC = spec
        _SERVICES[name] = cls
        return cls

    return register


@functools.cache
def _load_classes() -> None:
    for module in CLASS_MODULES:
        importlib.import_module(f"armsight.wire.msgs.{module}")


def message_class(name: str) -> type[Message]:
    """The class of the message ``name`` (``sensor_msgs/msg/Image``, ``std_srvs/srv/Trigger_Request``)."""
    _load_classes()
    try:
        return _MESSAGES[name]
    except KeyError:
        raise ConfigError(f"unknown message type {name!r}") from None


def service_class(name: str) -> type[Service]:
    _load_classes()
    try:
        return _SERVICES[name]
    except KeyError:
        raise ConfigError(f"unknown service type {name!r}") from None


def message_names() -> list[str]:
    """Every registered message type, services' requests and responses included, sorted."""
    _load_classes()
    return sorted(_MESSAGES)


def service_names() -> list[str]:
    _load_classes()
    return sorted(_SERVICES)


DEFINITION_DELIMITER = "=" * 80
_PRIMITIVE_NAMES = frozenset(("bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
                              "int32", "uint32", "int64", "uint64", "string"))
# a line's first word (its type) followed by an optional array suffix and a blank; '#' lines never match
_LINE_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")


def _dependencies(text: str, package: str) -> list[str]:
    """The message types a definition's lines name, spelled as written (``std_msgs/Header``; a bare name
    gets its package), sorted: the order rosbag2 appends them in."""
    found = set()
    for m in _LINE_TYPE.finditer(text):
        t = m.group(1)
        if t not in _PRIMITIVE_NAMES:
            found.add(t if "/" in t else f"{package}/{t}")
    return sorted(found)


def _msg_file_name(written: str) -> str:
    parts = written.split("/")
    return written if len(parts) == 3 else f"{parts[0]}/msg/{parts[-1]}"


def complete_definition(name: str) -> str:
    """The definition of ``name`` with every type it uses, in rosbag2's ``ros2msg`` form (what a bag's MCAP
    schema holds): the type's own text, then for each dependency, depth first and each once, a line of 80
    ``=``, ``MSG: <type as written>`` and its text. A service starts with its own ``SRV:`` delimiter."""
    seen: set[str] = set()

    def append(text: str, package: str) -> str:
        out = text
        for dep in _dependencies(text, package):
            if dep not in seen:
                seen.add(dep)
                out += f"\n{DEFINITION_DELIMITER}\nMSG: {dep}\n"
                out += append(definition_text(_msg_file_name(dep)), dep.split("/")[0])
        return out

    package, kind, _ = name.split("/")
    text = definition_text(name)
    if kind == "srv":
        seen.add(name)
        return f"{DEFINITION_DELIMITER}\nSRV: {name}\n" + append(text, package)
    return append(text, package)


def interface_names() -> list[str]:
    """Every shipped definition (``pkg/msg/Name`` and ``pkg/srv/Name``), sorted."""
    return sorted(
        f"{p.parent.parent.name}/{p.parent.name}/{p.stem}"
        for p in INTERFACES_DIR.glob("*/*/*") if p.suffix in (".msg", ".srv") and p.suffix[1:] == p.parent.name
    )
