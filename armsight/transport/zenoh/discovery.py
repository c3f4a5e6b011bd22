"""The ROS 2 graph as a set of liveliness tokens: what ``node list``, ``topic list`` and ``service list`` show.

Fed with token keys as they appear and go (a liveliness subscriber) or all at once (a liveliness get).
Tokens that are not rmw_zenoh's are counted and otherwise ignored: a stray peer must not break discovery.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from armsight.transport.zenoh.errors import WireFormatError
from armsight.transport.zenoh.liveliness import EndpointInfo, EntityKind, NodeInfo, parse_token


@dataclass
class GraphView:
    nodes: dict[str, NodeInfo] = field(default_factory=dict)
    endpoints: dict[str, EndpointInfo] = field(default_factory=dict)
    ignored: int = 0

    @classmethod
    def from_keys(cls, keys) -> GraphView:
        view = cls()
        for key in keys:
            view.apply(str(key), alive=True)
        return view

    def apply(self, key: str, alive: bool) -> NodeInfo | EndpointInfo | None:
        """One token appeared (``alive``) or went; returns what it described, ``None`` if not a token."""
        try:
            info = parse_token(key)
        except WireFormatError:
            self.ignored += 1
            return None
        table = self.nodes if isinstance(info, NodeInfo) else self.endpoints
        if alive:
            table[key] = info  # type: ignore[assignment]
        else:
            table.pop(key, None)
        return info

    def node_names(self) -> list[str]:
        """Fully qualified node names, sorted; a name held by two sessions is listed twice, as ros2 does."""
        return sorted(n.fully_qualified_name for n in self.nodes.values())

    def _names_and_types(self, topic: bool) -> dict[str, list[str]]:
        out: dict[str, set[str]] = {}
        for e in self.endpoints.values():
            if e.kind.is_topic == topic:
                out.setdefault(e.name, set()).add(e.ros_type)
        return {name: sorted(types) for name, types in sorted(out.items())}

    def topic_names_and_types(self) -> dict[str, list[str]]:
        return self._names_and_types(topic=True)

    def service_names_and_types(self) -> dict[str, list[str]]:
        return self._names_and_types(topic=False)

    def endpoints_of(self, name: str, kind: EntityKind) -> list[EndpointInfo]:
        return sorted((e for e in self.endpoints.values() if e.name == name and e.kind == kind),
                      key=lambda e: (e.node.zid, e.entity_id))
