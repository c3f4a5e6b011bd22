"""Messages to and from plain data (dicts, lists, numbers, strings): what ``topic echo`` prints and what
``topic pub`` / ``service call`` read (``"{data: false}"``), in the shape ``ros2 topic echo`` uses."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import yaml

from armsight.errors import ConfigError
from armsight.wire.cdr import DTYPES
from armsight.wire.idl import ARRAY, SCALAR, FieldType
from armsight.wire.registry import Message, message_class

# the IDL names ros2 prints in an array's summary
_IDL_NAMES = {"float64": "double", "float32": "float", "bool": "boolean", "byte": "octet", "char": "uint8"}


def _summary(t: FieldType, n: int) -> str:
    base = _IDL_NAMES.get(t.base, t.base.split("/")[-1] if t.is_nested else t.base)
    if t.kind == ARRAY:
        return f"<array type: {base}[{t.size}]>"
    return f"<sequence type: {base}, length: {n}>"


def _scalar(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def to_dict(msg: Message, array_limit: int | None = None) -> dict[str, Any]:
    """``msg`` as nested dicts of plain values, fields in definition order. Arrays and sequences with more
    than ``array_limit`` elements (None: no limit) become a one-line summary, as ``ros2 topic echo --no-arr``
    prints them (``<sequence type: uint8, length: 921600>``)."""
    out: dict[str, Any] = {}
    for f in msg.SPEC.fields:
        v = getattr(msg, f.name)
        t = f.type
        if t.kind == SCALAR:
            out[f.name] = to_dict(v, array_limit) if t.is_nested else _scalar(v)
            continue
        if t.is_primitive and not isinstance(v, np.ndarray):
            v = np.frombuffer(v, np.uint8) if isinstance(v, bytes | bytearray | memoryview) else np.asarray(v)
        n = v.size if isinstance(v, np.ndarray) else len(v)
        if array_limit is not None and n > array_limit:
            out[f.name] = _summary(t, n)
        elif t.is_nested:
            out[f.name] = [to_dict(e, array_limit) for e in v]
        elif t.is_primitive:
            out[f.name] = v.reshape(-1).tolist()
        else:
            out[f.name] = list(v)
    return out


def to_yaml(msg: Message, array_limit: int | None = 128) -> str:
    """``msg`` as the YAML block ``ros2 topic echo`` prints (without its ``---`` separator). Non-ASCII text is
    escaped, so that any string reads back exactly."""
    return yaml.safe_dump(to_dict(msg, array_limit), sort_keys=False, default_flow_style=False)


def _value(t: FieldType, v: Any, where: str) -> Any:
    if t.kind == SCALAR:
        if t.is_nested:
            return from_dict(t.base, v, where)
        if t.is_string:
            if not isinstance(v, str):
                raise ConfigError(f"{where} must be a string", value=v)
            return v
        if t.base == "bool":
            if not isinstance(v, bool):
                raise ConfigError(f"{where} must be true or false", value=v)
            return v
        if t.base in ("float32", "float64"):
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ConfigError(f"{where} must be a number", value=v)
            return float(v)
        if isinstance(v, bool) or not isinstance(v, int):
            raise ConfigError(f"{where} must be an integer ({t.base})", value=v)
        info = np.iinfo(DTYPES[t.base])
        if not info.min <= v <= info.max:
            raise ConfigError(f"{where}: {v} is out of {t.base}'s range")
        return v
    if isinstance(v, str | bytes) or not hasattr(v, "__len__"):
        raise ConfigError(f"{where} must be a list", value=v)
    if t.kind == ARRAY and len(v) != t.size:
        raise ConfigError(f"{where} needs {t.size} elements", value=len(v))
    if t.size and t.kind != ARRAY and len(v) > t.size:
        raise ConfigError(f"{where} holds at most {t.size} elements", value=len(v))
    element = FieldType(t.base, SCALAR, 0, t.string_bound)
    items = [_value(element, e, f"{where}[{i}]") for i, e in enumerate(v)]
    if t.is_primitive:
        return np.array(items, dtype=DTYPES[t.base])
    return items


def from_dict(cls: type[Message] | str, values: Mapping[str, Any] | None, where: str = "") -> Message:
    """A message of type ``cls`` (a class or a ROS 2 name) from nested mappings; fields left out keep their
    defaults. A wrong field name or value raises ConfigError naming the field."""
    if isinstance(cls, str):
        cls = message_class(cls)
    values = {} if values is None else values
    where = where or cls.TYPE_NAME
    if not isinstance(values, Mapping):
        raise ConfigError(f"{where} must be a mapping of field names to values", value=values)
    fields = {f.name: f for f in cls.SPEC.fields}
    unknown = [k for k in values if k not in fields]
    if unknown:
        raise ConfigError(f"{where} has no field {unknown[0]!r} (fields: {', '.join(fields) or 'none'})")
    return cls(**{k: _value(fields[k].type, v, f"{where}.{k}") for k, v in values.items()})
