"""RIHS01 type hashes (REP 2011) and DDS type names, computed from the definitions.

The hash is sha256 over a JSON text of the type's description: the type itself (``type_name`` and its fields,
each with its ``type_id``, ``capacity``, ``string_capacity`` and ``nested_type_name``) and every type it refers
to, directly or not, sorted by name. The JSON is written as rosidl writes it: keys in that order, ``", "`` and
``": "`` as separators, ASCII only. Default values and constants are not part of it. A service's description
has three fields, ``request_message``, ``response_message`` and ``event_message``, and refers to those three
messages; the event message is ``info`` (``service_msgs/msg/ServiceEventInfo``) and a request and a response,
each a sequence of at most one.
"""

from __future__ import annotations

import functools
import hashlib
import json
from typing import Any

from armsight.wire.idl import ARRAY, SCALAR, Field, FieldType, MessageSpec
from armsight.wire.registry import message_spec, service_spec

RIHS01_PREFIX = "RIHS01_"
# what ROS 2 Humble peers (rmw_zenoh included) put where later distributions put the hash
HUMBLE_TYPE_HASH = "TypeHashNotSupported"
SERVICE_EVENT_INFO = "service_msgs/msg/ServiceEventInfo"

# type_description_interfaces/msg/FieldType's ids of the element types; arrays add 48, bounded sequences 96,
# unbounded sequences 144
_TYPE_IDS = {
    "nested": 1, "int8": 2, "uint8": 3, "char": 3, "int16": 4, "uint16": 5, "int32": 6, "uint32": 7,
    "int64": 8, "uint64": 9, "float32": 10, "float64": 11, "bool": 15, "byte": 16, "string": 17,
    "bounded_string": 21,
}


def type_id(t: FieldType) -> int:
    if t.is_nested:
        base = _TYPE_IDS["nested"]
    elif t.is_string:
        base = _TYPE_IDS["bounded_string" if t.string_bound else "string"]
    else:
        base = _TYPE_IDS[t.base]
    if t.kind == SCALAR:
        return base
    if t.kind == ARRAY:
        return base + 48
    return base + (96 if t.size else 144)


def _field(f: Field) -> dict[str, Any]:
    t = f.type
    return {
        "name": f.name,
        "type": {
            "type_id": type_id(t),
            "capacity": t.size if t.kind != SCALAR else 0,
            "string_capacity": t.string_bound,
            "nested_type_name": t.base if t.is_nested else "",
        },
    }


def _individual(spec: MessageSpec) -> dict[str, Any]:
    return {"type_name": spec.name, "fields": [_field(f) for f in spec.wire_fields]}


def _event_spec(service: str) -> MessageSpec:
    spec = service_spec(service)
    return MessageSpec(f"{service}_Event", (
        Field("info", FieldType(SERVICE_EVENT_INFO)),
        Field("request", FieldType(spec.request.name, "sequence", 1)),
        Field("response", FieldType(spec.response.name, "sequence", 1)),
    ))


def _service_as_spec(service: str) -> MessageSpec:
    return MessageSpec(service, (
        Field("request_message", FieldType(f"{service}_Request")),
        Field("response_message", FieldType(f"{service}_Response")),
        Field("event_message", FieldType(f"{service}_Event")),
    ))


def _spec(name: str) -> MessageSpec:
    if name.endswith("_Event") and "/srv/" in name:
        return _event_spec(name[: -len("_Event")])
    if "/srv/" in name and not name.endswith(("_Request", "_Response")):
        return _service_as_spec(name)
    return message_spec(name)


def type_description(name: str) -> dict[str, Any]:
    """The description of ``pkg/msg/Name`` or ``pkg/srv/Name`` (its parts too: ``pkg/srv/Name_Request``,
    ``_Response``, ``_Event``) with every referenced type, as rosidl hashes it."""
    top = _spec(name)
    seen: set[str] = set()
    queue = list(top.nested_types())
    while queue:
        n = queue.pop()
        if n not in seen:
            seen.add(n)
            queue.extend(_spec(n).nested_types())
    return {
        "type_description": _individual(top),
        "referenced_type_descriptions": [_individual(_spec(n)) for n in sorted(seen)],
    }


def canonical_json(name: str) -> str:
    return json.dumps(type_description(name), ensure_ascii=True, indent=None, separators=(", ", ": "),
                      sort_keys=False, allow_nan=False)


@functools.cache
def type_hash(name: str) -> str:
    """``RIHS01_<64 hex digits>`` of a message or service type."""
    return RIHS01_PREFIX + hashlib.sha256(canonical_json(name).encode("utf-8")).hexdigest()


def key_type_hash(name: str, distro: str = "jazzy") -> str:
    """The hash as it goes into rmw_zenoh's key expressions: :func:`type_hash`, or for ``distro="humble"``
    :data:`HUMBLE_TYPE_HASH`."""
    return HUMBLE_TYPE_HASH if distro.lower() == "humble" else type_hash(name)


def dds_type_name(name: str) -> str:
    """The type name DDS and rmw_zenoh use: ``sensor_msgs/msg/Image`` -> ``sensor_msgs::msg::dds_::Image_``,
    ``std_srvs/srv/Trigger`` -> ``std_srvs::srv::dds_::Trigger_``."""
    pkg, kind, type_name = name.split("/")
    return f"{pkg}::{kind}::dds_::{type_name}_"


def ros_type_name(dds_name: str) -> str:
    """The inverse of :func:`dds_type_name`."""
    parts = dds_name.split("::")
    if len(parts) != 4 or parts[2] != "dds_" or not parts[3].endswith("_"):
        raise ValueError(f"not a DDS type name: {dds_name!r}")
    return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"
