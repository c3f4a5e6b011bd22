"""``serialize(msg) -> bytearray`` and ``deserialize(payload, type) -> msg``: CDR with the encapsulation header,
through the per-type functions :mod:`armsight.wire.cdr` generates (compiled on a type's first use)."""

from __future__ import annotations

import struct
import threading
from typing import Any, TypeVar

from armsight.wire.cdr import ENCAPSULATION_LE, HEADER_SIZE, RUNTIME, Deserializer, Serializer, WireError, generate
from armsight.wire.registry import Message, message_class

T = TypeVar("T", bound=Message)

_lock = threading.Lock()
_compiled: dict[type, tuple[Serializer, Deserializer]] = {}


def _suffix(name: str) -> str:
    return name.replace("/", "__")


def _compile(cls: type[Message]) -> tuple[Serializer, Deserializer]:
    done = _compiled.get(cls)
    if done is not None:
        return done
    spec = cls.SPEC
    namespace: dict[str, Any] = dict(RUNTIME)
    nested: dict[str, str] = {}
    for name in spec.nested_types():
        if name not in nested:
            ser, de = _compile(message_class(name))
            nested[name] = _suffix(name)
            namespace[f"ser_{_suffix(name)}"] = ser
            namespace[f"de_{_suffix(name)}"] = de
    me = _suffix(spec.name)
    source, consts = generate(spec, me, nested)
    namespace.update(consts)
    namespace[f"CLS_{me}"] = cls
    exec(compile(source, f"<cdr {spec.name}>", "exec"), namespace)  # noqa: S102 - source generated from specs
    done = (namespace[f"ser_{me}"], namespace[f"de_{me}"])
    _compiled[cls] = done
    return done


def codec(cls: type[Message]) -> tuple[Serializer, Deserializer]:
    """The compiled (serializer, deserializer) of a message class: ``ser(msg, buf)`` appends to a bytearray
    that starts with the 4-byte header; ``de(view, pos) -> (msg, end)``."""
    done = _compiled.get(cls)
    if done is None:
        with _lock:
            done = _compile(cls)
    return done


def source(cls: type[Message]) -> str:
    """The generated source of a type's functions (for reading and debugging)."""
    return generate(cls.SPEC, _suffix(cls.SPEC.name), {n: _suffix(n) for n in cls.SPEC.nested_types()})[0]


def serialize_into(msg: Message, buf: bytearray) -> bytearray:
    """Appends ``msg``'s payload (encapsulation header included) to the empty ``buf``; returns it. The caller's
    buffer can be reused (``del buf[:]``) to save an allocation per message."""
    if buf:
        raise ValueError("serialize_into needs an empty buffer")
    cls = type(msg)
    if not (isinstance(cls, type) and issubclass(cls, Message) and hasattr(cls, "SPEC")):
        raise WireError(f"{cls.__qualname__} is not a registered message type of armsight.wire")
    ser = codec(cls)[0]
    buf += ENCAPSULATION_LE
    try:
        ser(msg, buf)
    except WireError:
        raise
    except (struct.error, TypeError, AttributeError, ValueError, OverflowError) as e:
        raise WireError(f"cannot encode {msg.TYPE_NAME}: {e}") from None
    return buf


def serialize(msg: Message) -> bytearray:
    """``msg`` as a CDR payload (little-endian, with the ``00 01 00 00`` header). A bytearray, not bytes:
    converting would copy the payload a second time, which for a camera frame costs more than encoding it
    (fresh pages for every frame)."""
    return serialize_into(msg, bytearray())


def deserialize(payload: bytes | bytearray | memoryview, cls: type[T] | str) -> T:
    """The message of type ``cls`` (a class or a ROS 2 name) in ``payload``. Numeric arrays in the result are
    views of ``payload``, not copies."""
    if isinstance(cls, str):
        cls = message_class(cls)  # type: ignore[assignment]
    if not (isinstance(cls, type) and issubclass(cls, Message) and hasattr(cls, "SPEC")):
        raise WireError(f"{cls!r} is not a registered message type of armsight.wire")
    de = codec(cls)[1]
    view = memoryview(payload)
    if view.ndim != 1 or view.itemsize != 1:
        view = view.cast("B")
    head = bytes(view[:2])
    if head != ENCAPSULATION_LE[:2]:
        kind = "big-endian CDR, not supported" if head == b"\x00\x00" else f"encapsulation {head.hex()}"
        raise WireError(f"{cls.TYPE_NAME}: payload is {kind}")  # type: ignore[union-attr]
    try:
        msg, end = de(view, HEADER_SIZE)
    except WireError:
        raise
    except (struct.error, IndexError, UnicodeDecodeError, ValueError) as e:
        raise WireError(f"cannot decode {cls.TYPE_NAME}: {e}") from None  # type: ignore[union-attr]
    # rmw implementations may pad the payload to a multiple of 4; more than that is not this type
    if len(view) - end > 3:
        raise WireError(f"{cls.TYPE_NAME}: {len(view) - end} bytes left after the message")  # type: ignore[union-attr]
    return msg
