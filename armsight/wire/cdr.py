"""ROS 2's CDR (little-endian, classic CDR as rmw implementations write it), compiled per message type.

A payload is the 4-byte encapsulation header ``00 01 00 00`` followed by the fields in definition order, each
aligned to its own size (1, 2, 4 or 8 bytes) counted from the first byte after the header; strings are a
``uint32`` length that includes the terminating NUL, then the bytes and the NUL; sequences a ``uint32`` count,
then the elements; fixed arrays the elements alone; a nested message its fields, in place, with no padding of
its own. A primitive sequence aligns to its element only when it has elements (what Fast-CDR and rosbags do).

Each type gets a serializer and a deserializer generated once as Python source from its field specs: a run of
primitive scalar fields becomes one precomputed :class:`struct.Struct` per possible start offset modulo 8
(the padding between the fields depends only on that), and a primitive array or sequence is one buffer copy
(serializing) or one ``np.frombuffer`` view of the payload (deserializing; no copy, read-only when the payload
is ``bytes``).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

import numpy as np

from armsight.errors import ArmsightError
from armsight.wire.idl import ARRAY, EMPTY_MEMBER, PRIMITIVES, SCALAR, SEQUENCE, Field, MessageSpec

ENCAPSULATION_LE = b"\x00\x01\x00\x00"
HEADER_SIZE = 4

# little-endian numpy dtypes of the primitives, for array and sequence fields
DTYPES: dict[str, np.dtype] = {
    name: np.dtype(np.bool_ if name == "bool" else "<" + fmt) for name, (_size, fmt) in PRIMITIVES.items()
}
_U32 = struct.Struct("<I")
_PAD = tuple(b"\x00" * n for n in range(8))


class WireError(ArmsightError, ValueError):
    """A payload that is not a valid CDR encoding of the type asked for, or a value that cannot be encoded."""


Serializer = Callable[[Any, bytearray], None]
Deserializer = Callable[[memoryview, int], tuple[Any, int]]


def run_structs(fields: list[Field]) -> tuple[struct.Struct, ...]:
    """For a run of primitive scalar fields: the Struct that packs them (padding included) when the run starts
    at each offset 0..7 modulo 8 from the start of the data."""
    out = []
    for start in range(8):
        fmt, pos = "<", start
        for f in fields:
            size, code = PRIMITIVES[f.type.base]
            pad = -pos % size
            fmt += "x" * pad + code
            pos += pad + size
        out.append(struct.Struct(fmt))
    return tuple(out)


def _groups(fields: tuple[Field, ...]) -> list[list[Field]]:
    """Fields split into runs of primitive scalars and single other fields."""
    groups: list[list[Field]] = []
    for f in fields:
        primitive_scalar = f.type.is_primitive and f.type.kind == SCALAR
        if primitive_scalar and groups and groups[-1][0].type.is_primitive and groups[-1][0].type.kind == SCALAR:
            groups[-1].append(f)
        else:
            groups.append([f])
    return groups


def _attr(f: Field) -> str:
    return f"m.{f.name}"


def generate(spec: MessageSpec, cls_name: str, nested: dict[str, str]) -> tuple[str, dict[str, Any]]:
    """Python source of ``ser_<cls_name>(m, b)`` and ``de_<cls_name>(d, p)`` for ``spec``, and the constants
    they refer to. ``nested`` maps a nested type's full name to the suffix of its functions' names."""
    consts: dict[str, Any] = {}
    ser = [f"def ser_{cls_name}(m, b):"]
    de = [f"def de_{cls_name}(d, p):"]
    args: list[str] = []
    empty = not spec.fields
    for gi, group in enumerate(_groups(spec.wire_fields)):
        f = group[0]
        t = f.type
        if t.is_primitive and t.kind == SCALAR:
            key = f"R{gi}"
            consts[key] = run_structs(group)
            if empty:
                ser.append(f"    b += b'\\x00'  # {EMPTY_MEMBER}")
                de.append("    d[p]")  # the placeholder byte must be there
                de.append("    p += 1")
                continue
            values = ", ".join(_attr(g) for g in group)
            names = ", ".join(f"v_{g.name}" for g in group)
            ser.append(f"    b += {key}[(len(b) + 4) & 7].pack({values})")
            de.append(f"    s = {key}[(p + 4) & 7]")
            de.append(f"    {names}, = s.unpack_from(d, p)")
            de.append("    p += s.size")
            args += [f"{g.name}=v_{g.name}" for g in group]
            continue
        v = f"v_{f.name}"
        args.append(f"{f.name}={v}")
        if t.kind == SCALAR:
            count = ""
        else:
            ser.append(f"    x = {_attr(f)}")
            if t.is_primitive:  # numbers: counted as elements of one buffer, whatever shape the array has
                dt = f"DT_{t.base}"
                consts[dt] = DTYPES[t.base]
                if PRIMITIVES[t.base][0] == 1 and t.base != "bool":
                    ser.append("    if type(x) is bytes or type(x) is bytearray:")
                    ser.append("        n = len(x)")
                    ser.append("    else:")
                    ser.append(f"        x = _contiguous(x, {dt})")
                    ser.append("        n = x.size")
                    ser.append("        x = x.data")
                else:
                    ser.append(f"    x = _contiguous(x, {dt})")
                    ser.append("    n = x.size")
                    ser.append("    x = x.data")
            else:
                ser.append("    n = len(x)")
            if t.kind == SEQUENCE:
                if t.size:
                    ser.append(f"    if n > {t.size}: raise WireError('{spec.name}.{f.name}: more than {t.size} "
                               "elements')")
                ser.append("    b += _PAD[(4 - len(b)) & 3]")
                ser.append("    b += _U32.pack(n)")
                de.append("    p += (4 - p) & 3")
                de.append("    n, = _U32.unpack_from(d, p)")
                de.append("    p += 4")
                if t.size:
                    de.append(f"    if n > {t.size}: raise WireError('{spec.name}.{f.name}: more than {t.size} "
                              "elements')")
                if not t.is_primitive:  # every element takes a byte at least: a count beyond that is garbage
                    de.append(f"    if n > len(d) - p: raise WireError(f'{spec.name}.{f.name}: count {{n}} at "
                              "byte {p - 4} runs past the payload')")
                count = "n"
            else:
                ser.append(f"    if n != {t.size}: raise WireError(f'{spec.name}.{f.name}: needs {t.size} elements, "
                           "got {n}')")
                count = str(t.size)
        if t.is_primitive:  # an array or a sequence of numbers: one copy in, one view out
            size = PRIMITIVES[t.base][0]
            if size > 1:
                guard = "    " if t.kind == ARRAY else "    if n: "
                ser.append(f"{guard}b += _PAD[(4 - len(b)) & {size - 1}]")
                de.append(f"{guard}p += (4 - p) & {size - 1}")
            ser.append("    b += x")
            de.append(f"    {v} = _frombuffer(d, {dt}, {count}, p)")
            de.append(f"    p += {count} * {size}" if size > 1 else f"    p += {count}")
        elif t.is_string:
            if count:
                ser.append("    for e in x:")
                ser.append("        _ser_string(e, b)")
                de.append(f"    {v} = []")
                de.append(f"    for _ in range({count}):")
                de.append("        e, p = _de_string(d, p)")
                de.append(f"        {v}.append(e)")
            else:
                ser.append(f"    _ser_string({_attr(f)}, b)")
                de.append(f"    {v}, p = _de_string(d, p)")
        else:
            fn = nested[t.base]
            if count:
                ser.append("    for e in x:")
                ser.append(f"        ser_{fn}(e, b)")
                de.append(f"    {v} = []")
                de.append(f"    for _ in range({count}):")
                de.append(f"        e, p = de_{fn}(d, p)")
                de.append(f"        {v}.append(e)")
            else:
                ser.append(f"    ser_{fn}({_attr(f)}, b)")
                de.append(f"    {v}, p = de_{fn}(d, p)")
    if len(ser) == 1:
        ser.append("    pass")
    de.append(f"    return CLS_{cls_name}({', '.join(args)}), p")
    return "\n".join(ser) + "\n\n" + "\n".join(de) + "\n", consts


def _contiguous(x: Any, dtype: np.dtype) -> np.ndarray:
    """``x`` as a C-contiguous array of ``dtype``, without a copy when it already is one."""
    if type(x) is not np.ndarray or x.dtype != dtype or not x.flags.c_contiguous:
        if isinstance(x, memoryview | bytes | bytearray):
            return np.frombuffer(x, dtype=dtype)
        x = np.ascontiguousarray(x, dtype=dtype)
    return x


def _frombuffer(d: memoryview, dtype: np.dtype, count: int, offset: int) -> np.ndarray:
    try:
        return np.frombuffer(d, dtype=dtype, count=count, offset=offset)
    except ValueError:
        raise WireError(f"payload ends inside an array of {count} {dtype} at byte {offset}") from None


def _ser_string(s: str, b: bytearray) -> None:
    data = s.encode("utf-8")
    b += _PAD[(4 - len(b)) & 3]
    b += _U32.pack(len(data) + 1)
    b += data
    b += b"\x00"


def _de_string(d: memoryview, p: int) -> tuple[str, int]:
    p += (4 - p) & 3
    (n,) = _U32.unpack_from(d, p)
    p += 4
    end = p + n
    if n == 0 or end > len(d) or d[end - 1] != 0:
        raise WireError(f"bad string at byte {p - 4}: length {n}")
    return str(d[p:end - 1], "utf-8"), end


RUNTIME: dict[str, Any] = {
    "_PAD": _PAD,
    "_U32": _U32,
    "_contiguous": _contiguous,
    "_frombuffer": _frombuffer,
    "_ser_string": _ser_string,
    "_de_string": _de_string,
    "WireError": WireError,
}
