"""armsight/cli/_ros2.py: the graph a listing command shows, from a stand-in session (no Zenoh)."""

from armsight.cli import _ros2
from armsight.transport.zenoh.discovery import GraphView
from armsight.transport.zenoh.liveliness import NodeInfo

OTHER, OWN = "1" * 32, "2" * 32


class Session:
    """Answers its gets with the views given, one per get, the last one from then on."""

    zid = OWN

    def __init__(self, *views: GraphView) -> None:
        self.views = list(views)
        self.gets = 0

    def graph(self, timeout: float, attempts: int) -> GraphView:
        self.gets += 1
        return self.views.pop(0) if len(self.views) > 1 else self.views[0]


def view(*nodes: NodeInfo) -> GraphView:
    return GraphView(nodes={f"{n.zid}/{n.node_id}": n for n in nodes})


def test_a_listing_takes_several_gets_even_when_one_takes_the_whole_window(monkeypatch):
    # The window is over after the first get (as when a loaded machine makes one get that slow), and the
    # first two answer with nothing, as a get just after the session opens may.
    monkeypatch.setattr(_ros2, "GRAPH_SETTLE_S", 0.0)
    talker = NodeInfo(0, OTHER, 0, "talker")
    session = Session(view(), view(), view(talker))
    got = _ros2.graph_now(session)
    assert session.gets == _ros2.GRAPH_MIN_GETS == 3
    assert [n.name for n in got.nodes.values()] == ["talker"]


def test_a_listing_leaves_out_the_listing_sessions_own_nodes(monkeypatch):
    monkeypatch.setattr(_ros2, "GRAPH_SETTLE_S", 0.0)
    got = _ros2.graph_now(Session(view(NodeInfo(0, OTHER, 0, "talker"), NodeInfo(0, OWN, 0, "me"))))
    assert [n.name for n in got.nodes.values()] == ["talker"]
