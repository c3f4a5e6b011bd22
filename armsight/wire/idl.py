"""The ROS 2 interface definition language, as far as armsight's types use it: ``.msg`` and ``.srv`` text parsed
into field specs.

A field's type is a primitive (``bool``, ``byte``, ``char``, ``int8`` .. ``uint64``, ``float32``, ``float64``,
``string``, ``string<=N``) or a nested message (``pkg/Name``, or ``Name`` in the same package), alone, as a
fixed array ``T[N]``, an unbounded sequence ``T[]`` or a bounded one ``T[<=N]``. ``TYPE NAME=VALUE`` lines are
constants; ``TYPE NAME VALUE`` gives a default. A ``.srv`` is a request and a response separated by ``---``.

As in rosidl, ``char`` is an unsigned byte (``uint8``) and ``byte`` an opaque one (``octet``): the two differ in
the type hash, not on the wire. A message with no fields carries one ``uint8`` that nobody reads
(:data:`EMPTY_MEMBER`), which is why an empty message is one byte of CDR.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from armsight.errors import ConfigError

# name -> (CDR size and alignment in bytes, struct format character)
PRIMITIVES: dict[str, tuple[int, str]] = {
    "bool": (1, "?"),
    "byte": (1, "B"),
    "char": (1, "B"),
    "int8": (1, "b"),
    "uint8": (1, "B"),
    "int16": (2, "h"),
    "uint16": (2, "H"),
    "int32": (4, "i"),
    "uint32": (4, "I"),
    "int64": (8, "q"),
    "uint64": (8, "Q"),
    "float32": (4, "f"),
    "float64": (8, "d"),
}
STRING = "string"
EMPTY_MEMBER = "structure_needs_at_least_one_member"

SCALAR, ARRAY, SEQUENCE = "scalar", "array", "sequence"

_FIELD_NAME = re.compile(r"^[a-z]([a-z0-9_]?[a-z0-9]+)*$")
_CONSTANT_NAME = re.compile(r"^[A-Z]([A-Z0-9_]?[A-Z0-9]+)*$")
_PACKAGE = re.compile(r"^[a-z]([a-z0-9_]?[a-z0-9]+)*$")
_TYPE_NAME = re.compile(r"^[A-Z][A-Za-z0-9]*$")
_TYPE = re.compile(r"^(?P<base>[A-Za-z0-9_/]+)(?:<=(?P<strbound>\d+))?(?:\[(?P<arr>(?:<=)?\d*)\])?$")


@dataclass(frozen=True)
class FieldType:
    """``base`` is a primitive name, ``"string"`` or a nested type's full name (``std_msgs/msg/Header``)."""

    base: str
    kind: str = SCALAR  # SCALAR, ARRAY (fixed length ``size``) or SEQUENCE (``size`` = bound, 0 = unbounded)
    size: int = 0
    string_bound: int = 0

    @property
    def is_primitive(self) -> bool:
        return self.base in PRIMITIVES

    @property
    def is_string(self) -> bool:
        return self.base == STRING

    @property
    def is_nested(self) -> bool:
        return not (self.is_primitive or self.is_string)


@dataclass(frozen=True)
class Field:
    name: str
    type: FieldType
    default: str | None = None  # the literal text of a default, if the definition gives one


@dataclass(frozen=True)
class Constant:
    name: str
    type: str
    value: bool | int | float | str


@dataclass(frozen=True)
class MessageSpec:
    name: str  # pkg/msg/Name (a service's parts: pkg/srv/Name_Request, pkg/srv/Name_Response)
    fields: tuple[Field, ...]
    constants: tuple[Constant, ...] = ()
    text: str = ""

    @property
    def package(self) -> str:
        return self.name.split("/")[0]

    @property
    def wire_fields(self) -> tuple[Field, ...]:
        """The fields as they go on the wire: an empty message carries its one placeholder byte."""
        return self.fields or (Field(EMPTY_MEMBER, FieldType("uint8")),)

    def nested_types(self) -> list[str]:
        """Full names of the message types this one's fields refer to, in field order."""
        return [f.type.base for f in self.fields if f.type.is_nested]


@dataclass(frozen=True)
class ServiceSpec:
    name: str  # pkg/srv/Name
    request: MessageSpec
    response: MessageSpec
    text: str = ""

    @property
    def package(self) -> str:
        return self.name.split("/")[0]


def _split_name(name: str, kind: str) -> tuple[str, str]:
    parts = name.split("/")
    if len(parts) != 3 or parts[1] != kind or not _PACKAGE.match(parts[0]) or not _TYPE_NAME.match(parts[2]):
        raise ConfigError(f"interface name {name!r}: expected pkg/{kind}/Name")
    return parts[0], parts[2]


def _resolve(base: str, package: str, where: str) -> str:
    if base in PRIMITIVES or base in (STRING, "wstring"):
        if base == "wstring":
            raise ConfigError(f"{where}: wstring is not supported")
        return base
    parts = base.split("/")
    if len(parts) == 1:
        pkg, name = package, parts[0]
    elif len(parts) == 2:
        pkg, name = parts
    elif len(parts) == 3 and parts[1] == "msg":
        pkg, name = parts[0], parts[2]
    else:
        raise ConfigError(f"{where}: type {base!r} is not pkg/Name")
    if not _PACKAGE.match(pkg) or not _TYPE_NAME.match(name):
        raise ConfigError(f"{where}: type {base!r} is not pkg/Name")
    return f"{pkg}/msg/{name}"


def parse_type(text: str, package: str, where: str = "type") -> FieldType:
    m = _TYPE.match(text)
    if not m:
        raise ConfigError(f"{where}: cannot read type {text!r}")
    base = _resolve(m.group("base"), package, where)
    string_bound = int(m.group("strbound") or 0)
    if string_bound and base != STRING:
        raise ConfigError(f"{where}: only strings take a bound, not {text!r}")
    arr = m.group("arr")
    if arr is None:
        return FieldType(base, SCALAR, 0, string_bound)
    if arr == "":
        return FieldType(base, SEQUENCE, 0, string_bound)
    if arr.startswith("<="):
        return FieldType(base, SEQUENCE, int(arr[2:]), string_bound)
    size = int(arr)
    if size <= 0:
        raise ConfigError(f"{where}: array size must be positive in {text!r}")
    return FieldType(base, ARRAY, size, string_bound)


def _constant_value(type_: str, literal: str, where: str) -> bool | int | float | str:
    try:
        if type_ == STRING:
            if len(literal) >= 2 and literal[0] == literal[-1] and literal[0] in "'\"":
                return literal[1:-1]
            return literal
        if type_ == "bool":
            low = literal.lower()
            if low in ("true", "1"):
                return True
            if low in ("false", "0"):
                return False
            raise ValueError(literal)
        if type_ in ("float32", "float64"):
            return float(literal)
        return int(literal, 0)
    except ValueError:
        raise ConfigError(f"{where}: constant value {literal!r} is not a {type_}") from None


def parse_message(name: str, text: str, kind: str = "msg") -> MessageSpec:
    """``text`` of the message ``name`` (``pkg/msg/Name``; ``kind="srv"`` for a service's halves, whose names
    are ``pkg/srv/Name_Request`` and ``pkg/srv/Name_Response``)."""
    package = name.split("/")[0]
    fields: list[Field] = []
    constants: list[Constant] = []
    seen: set[str] = set()
    for lineno, raw in enumerate(text.splitlines(), 1):
        where = f"{name} line {lineno}"
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        type_text, _, rest = line.partition(" ")
        rest = rest.strip()
        ftype = parse_type(type_text, package, where)
        head = re.match(r"^([A-Za-z][A-Za-z0-9_]*)\s*=\s*(.*)$", rest)
        if head:  # a constant: for strings the value runs to the end of the line, '#' included
            cname, literal = head.group(1), head.group(2)
            if ftype.kind != SCALAR or ftype.is_nested:
                raise ConfigError(f"{where}: constant {cname} must be a primitive or a string")
            if not _CONSTANT_NAME.match(cname):
                raise ConfigError(f"{where}: constant name {cname!r} must be UPPER_CASE")
            if ftype.base != STRING:
                literal = literal.split("#", 1)[0].strip()
            constants.append(Constant(cname, ftype.base, _constant_value(ftype.base, literal, where)))
            continue
        rest = rest.split("#", 1)[0].strip()
        fname, _, default = rest.partition(" ")
        if not _FIELD_NAME.match(fname):
            raise ConfigError(f"{where}: field name {fname!r} must be lower_snake_case")
        if fname in seen:
            raise ConfigError(f"{where}: field {fname!r} appears twice")
        seen.add(fname)
        fields.append(Field(fname, ftype, default.strip() or None))
    return MessageSpec(name, tuple(fields), tuple(constants), text)


def parse_service(name: str, text: str) -> ServiceSpec:
    _split_name(name, "srv")
    lines = text.splitlines()
    cut = [i for i, line in enumerate(lines) if line.strip() == "---"]
    if len(cut) != 1:
        raise ConfigError(f"{name}: a service needs exactly one '---' line, found {len(cut)}")
    request = "\n".join(lines[: cut[0]])
    response = "\n".join(lines[cut[0] + 1:])
    return ServiceSpec(
        name,
        parse_message(f"{name}_Request", request + "\n" if request else "", "srv"),
        parse_message(f"{name}_Response", response + "\n" if response else "", "srv"),
        text,
    )


def check_message_name(name: str) -> None:
    _split_name(name, "msg")
