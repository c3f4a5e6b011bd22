"""Liveliness tokens: how rmw_zenoh peers discover each other's nodes, topics and services.

Every entity holds a token while it exists; ``ros2 node list``, ``topic list`` and ``service list`` read
them. A node's key is ``@ros2_lv/<domain>/<zid>/<node id>/<node id>/NN/<enclave>/<namespace>/<name>``; a
publisher's (MP), subscription's (MS), service server's (SS) or client's (SC) key continues the node's
identity with its own entity id and adds ``<mangled name>/<dds type>/<type hash>/<qos>``. Names are mangled
(``/`` -> ``%``; no enclave and the root namespace are ``%``), ``<zid>`` is the session's Zenoh id as Zenoh
prints it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import StrEnum

from armsight.errors import ConfigError
from armsight.transport.zenoh import names
from armsight.transport.zenoh.errors import WireFormatError
from armsight.transport.zenoh.qos import QoSProfile

ADMIN_SPACE = "@ros2_lv"
_ZID = re.compile(r"^[0-9a-f]{1,32}$")
_NODE_CHUNKS = 9
_ENDPOINT_CHUNKS = 13


class EntityKind(StrEnum):
    NODE = "NN"
    PUBLISHER = "MP"
    SUBSCRIPTION = "MS"
    SERVICE = "SS"
    CLIENT = "SC"

    @property
    def is_topic(self) -> bool:
        return self in (EntityKind.PUBLISHER, EntityKind.SUBSCRIPTION)

    @property
    def is_service(self) -> bool:
        return self in (EntityKind.SERVICE, EntityKind.CLIENT)


def liveliness_selector(domain_id: int) -> str:
    """Every token of a domain (for a liveliness subscriber or get)."""
    return f"{ADMIN_SPACE}/{names.check_domain_id(domain_id)}/**"


@dataclass(frozen=True)
class NodeInfo:
    """A node as its token describes it."""

    domain_id: int
    zid: str
    node_id: int
    name: str
    namespace: str = "/"
    enclave: str = ""

    def __post_init__(self) -> None:
        names.check_domain_id(self.domain_id)
        if not _ZID.match(self.zid):
            raise WireFormatError(f"not a Zenoh id (lowercase hex): {self.zid!r}")
        if self.node_id < 0:
            raise WireFormatError(f"negative node id {self.node_id}")
        names.check_node_name(self.name)
        names.check_namespace(self.namespace)

    @property
    def fully_qualified_name(self) -> str:
        return f"{self.namespace.rstrip('/')}/{self.name}"

    def _prefix(self, entity_id: int, kind: EntityKind) -> str:
        return "/".join([
            ADMIN_SPACE, str(self.domain_id), self.zid, str(self.node_id), str(entity_id), kind.value,
            names.mangle(self.enclave), names.mangle(self.namespace), names.mangle(self.name),
        ])

    def token_key(self) -> str:
        return self._prefix(self.node_id, EntityKind.NODE)


@dataclass(frozen=True)
class EndpointInfo:
    """A publisher, subscription, service server or client as its token describes it.

    ``type_hash`` is the chunk as it travels (a RIHS01 string, or Humble's placeholder).
    """

    node: NodeInfo
    entity_id: int
    kind: EntityKind
    name: str
    ros_type: str
    type_hash: str
    qos: QoSProfile

    def __post_init__(self) -> None:
        if self.kind == EntityKind.NODE:
            raise WireFormatError("an endpoint is not a node (NN)")
        if self.entity_id < 0:
            raise WireFormatError(f"negative entity id {self.entity_id}")
        names.check_full_name(self.name, "service" if self.kind.is_service else "topic")
        names.dds_type_name(self.ros_type)
        if not self.type_hash or "/" in self.type_hash:
            raise WireFormatError(f"bad type hash chunk {self.type_hash!r}")

    def token_key(self) -> str:
        return "/".join([
            self.node._prefix(self.entity_id, self.kind), names.mangle(self.name),
            names.dds_type_name(self.ros_type), self.type_hash, self.qos.to_keyexpr(),
        ])


def parse_token(key: str) -> NodeInfo | EndpointInfo:
    """A token key back into what it describes; :class:`WireFormatError` for anything else."""
    chunks = key.split("/")
    if len(chunks) < _NODE_CHUNKS or chunks[0] != ADMIN_SPACE:
        raise WireFormatError(f"not an rmw_zenoh liveliness token: {key!r}")
    _, domain, zid, node_id, entity_id, kind_chunk, enclave, namespace, node_name = chunks[:_NODE_CHUNKS]
    try:
        kind = EntityKind(kind_chunk)
    except ValueError as exc:
        raise WireFormatError(f"unknown entity kind {kind_chunk!r} in token {key!r}") from exc
    expected = _NODE_CHUNKS if kind == EntityKind.NODE else _ENDPOINT_CHUNKS
    if len(chunks) != expected:
        raise WireFormatError(f"a {kind.value} token has {expected} chunks, got {len(chunks)}: {key!r}")
    for label, value in (("domain", domain), ("node id", node_id), ("entity id", entity_id)):
        if not value.isdigit():
            raise WireFormatError(f"non-numeric {label} {value!r} in token {key!r}")
    try:
        node = NodeInfo(int(domain), zid, int(node_id), names.unmangle_name(node_name),
                        names.unmangle_namespace(namespace), names.unmangle_enclave(enclave))
        if kind == EntityKind.NODE:
            return node
        topic, dds_type, type_hash, qos = chunks[_NODE_CHUNKS:]
        return EndpointInfo(node, int(entity_id), kind, names.unmangle_name(topic), names.ros_type_name(dds_type),
                            type_hash, QoSProfile.from_keyexpr(qos))
    except WireFormatError:
        raise
    except (ConfigError, ValueError) as exc:  # a peer's bad name is bad input from the network, not ours
        raise WireFormatError(f"{exc} in token {key!r}") from exc
