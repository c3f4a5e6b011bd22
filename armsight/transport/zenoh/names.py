"""ROS 2 names as rmw_zenoh writes them: DDS type names, key expressions, mangled names, the domain id.

A topic or service is the key expression ``<domain>/<name without its leading slash>/<dds type>/<type hash>``,
for example ``0/depth_cam/rgb/image_raw/sensor_msgs::msg::dds_::Image_/RIHS01_d31d...``. The type hash is
RIHS01 over the type description (REP 2011), computed elsewhere and taken here as a string; Humble has no
type hashes and puts :data:`HUMBLE_TYPE_HASH` in its place.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping

from armsight.errors import ConfigError
from armsight.transport.zenoh.errors import WireFormatError

HUMBLE_TYPE_HASH = "TypeHashNotSupported"
# Distros whose rmw_zenoh puts a RIHS01 hash in keys and tokens; Humble is the one without.
HASHING_DISTROS = ("iron", "jazzy", "kilted", "rolling")
DISTROS = ("humble", *HASHING_DISTROS)
DEFAULT_DISTRO = "jazzy"
DOMAIN_ENV = "ROS_DOMAIN_ID"

# "/" inside a name would split a liveliness token's chunks, and a chunk may not be empty.
SLASH_REPLACEMENT = "%"

_ROS_TYPE = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)/(msg|srv)/([A-Za-z][A-Za-z0-9_]*)$")
_DDS_TYPE = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)::(msg|srv)::dds_::([A-Za-z][A-Za-z0-9_]*)_$")
_RIHS01 = re.compile(r"^RIHS01_[0-9a-f]{64}$")
# A fully qualified topic or service name, as rcl expands it (no "~", no substitutions left).
_FULL_NAME = re.compile(r"^(/[A-Za-z_][A-Za-z0-9_]*)+$")
_NAMESPACE = re.compile(r"^/$|^(/[A-Za-z_][A-Za-z0-9_]*)+$")
_NODE_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def dds_type_name(ros_type: str) -> str:
    """``sensor_msgs/msg/Image`` -> ``sensor_msgs::msg::dds_::Image_`` (the name in keys and tokens)."""
    m = _ROS_TYPE.match(ros_type)
    if not m:
        raise ConfigError("not a ROS 2 type name like 'sensor_msgs/msg/Image'", key="type", value=ros_type)
    pkg, kind, name = m.groups()
    return f"{pkg}::{kind}::dds_::{name}_"


def ros_type_name(dds_type: str) -> str:
    """The inverse of :func:`dds_type_name`, for types read off the network."""
    m = _DDS_TYPE.match(dds_type)
    if not m:
        raise WireFormatError(f"not an rmw_zenoh type name: {dds_type!r}")
    pkg, kind, name = m.groups()
    return f"{pkg}/{kind}/{name}"


def check_distro(distro: str) -> str:
    if distro not in DISTROS:
        raise ConfigError(f"unknown ROS 2 distro; one of {', '.join(DISTROS)}", key="ros_distro", value=distro)
    return distro


def wire_type_hash(type_hash: str, distro: str = DEFAULT_DISTRO) -> str:
    """The hash chunk a peer of ``distro`` writes: the RIHS01 string itself, or Humble's placeholder."""
    if check_distro(distro) == "humble":
        return HUMBLE_TYPE_HASH
    if not _RIHS01.match(type_hash):
        raise ConfigError("not a RIHS01 type hash ('RIHS01_' and 64 lowercase hex digits)", key="type_hash",
                          value=type_hash)
    return type_hash


def check_full_name(name: str, what: str = "topic") -> str:
    """A fully qualified name (``/a/b``); private (``~/x``) and relative names are the graph's to expand."""
    if not _FULL_NAME.match(name):
        raise ConfigError(f"not a fully qualified ROS 2 {what} name like '/a/b'", key=what, value=name)
    return name


def check_namespace(namespace: str) -> str:
    if not _NAMESPACE.match(namespace):
        raise ConfigError("not a ROS 2 namespace like '/' or '/arm'", key="namespace", value=namespace)
    return namespace


def check_node_name(name: str) -> str:
    if not _NODE_NAME.match(name):
        raise ConfigError("not a ROS 2 node name (letters, digits, '_')", key="node", value=name)
    return name


def check_domain_id(domain_id: int) -> int:
    if isinstance(domain_id, bool) or not isinstance(domain_id, int) or domain_id < 0:
        raise ConfigError("a ROS 2 domain id is a non-negative integer", key=DOMAIN_ENV, value=domain_id)
    return domain_id


def domain_id_from_env(environ: Mapping[str, str] | None = None) -> int:
    """``ROS_DOMAIN_ID`` as ROS 2 reads it: unset or empty is domain 0."""
    env = os.environ if environ is None else environ
    raw = env.get(DOMAIN_ENV, "").strip()
    if not raw:
        return 0
    if not raw.isdigit():
        raise ConfigError("a ROS 2 domain id is a non-negative integer", key=DOMAIN_ENV, value=raw)
    return int(raw)


def key_expr(domain_id: int, name: str, ros_type: str, type_hash: str, distro: str = DEFAULT_DISTRO) -> str:
    """The key a topic's samples or a service's queries travel on (the same form for both)."""
    check_domain_id(domain_id)
    check_full_name(name)
    return f"{domain_id}/{name[1:]}/{dds_type_name(ros_type)}/{wire_type_hash(type_hash, distro)}"


def mangle(name: str) -> str:
    """A name as one token chunk: ``/`` -> ``%``; empty (no enclave) and the root namespace are ``%``."""
    if name in ("", "/"):
        return SLASH_REPLACEMENT
    return name.replace("/", SLASH_REPLACEMENT)


def unmangle_namespace(chunk: str) -> str:
    """``%`` -> ``/``, ``%arm%left`` -> ``/arm/left``."""
    return chunk.replace(SLASH_REPLACEMENT, "/")


def unmangle_enclave(chunk: str) -> str:
    """``%`` (no enclave) -> ``""``, ``%secure`` -> ``/secure``."""
    return "" if chunk == SLASH_REPLACEMENT else chunk.replace(SLASH_REPLACEMENT, "/")


def unmangle_name(chunk: str) -> str:
    """``%depth_cam%rgb%image_raw`` -> ``/depth_cam/rgb/image_raw``."""
    return chunk.replace(SLASH_REPLACEMENT, "/")
