"""The graph over Zenoh: two graphs (two sessions, as two processes would have) through a router on 127.0.0.1.

Each graph keeps its own endpoints in process; what crosses goes as rmw_zenoh CDR and arrives as
armsight.wire messages at a spin of the receiving graph. Conditions are waited for generously (a loaded
machine); nothing is timed.
"""

import time

import pytest

from armsight.graph import Graph, GraphError, qos_profile_latched_state
from armsight.graph.executor import ManualClock
from armsight.graph.zenoh_transport import ZenohTransport
from armsight.transport.zenoh.config import SessionSettings
from armsight.transport.zenoh.liveliness import EntityKind
from armsight.transport.zenoh.router import ZenohRouter
from armsight.transport.zenoh.session import ZenohSession
from armsight.wire.msgs import std_msgs, std_srvs

WAIT_S = 30.0


@pytest.fixture(scope="module")
def locator():
    with ZenohRouter(["tcp/127.0.0.1:0"]) as router:
        (loc,) = router.locators()
        yield loc


def zenoh_graph(locator: str) -> Graph:
    settings = SessionSettings.from_flags(connect=[locator], listen=["tcp/127.0.0.1:0"])
    return Graph(ManualClock(), transport=ZenohTransport(ZenohSession(settings, domain_id=0)))


@pytest.fixture
def graphs(locator):
    a, b = zenoh_graph(locator), zenoh_graph(locator)
    yield a, b
    a.close()
    b.close()


def spin_until(graphs, condition, what: str) -> None:
    deadline = time.monotonic() + WAIT_S
    while not condition():
        for g in graphs:
            g.spin_once()
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.005)


def test_messages_cross_as_wire_classes_and_stay_single_in_process(graphs):
    a, b = graphs
    talker, listener, local = a.create_node("talker"), b.create_node("listener"), a.create_node("local_listener")
    got, got_local = [], []
    listener.create_subscription(std_msgs.String, "/chatter", got.append)
    local.create_subscription(std_msgs.String, "/chatter", got_local.append)
    pub = talker.create_publisher(std_msgs.String, "/chatter")
    spin_until(graphs, lambda: pub.get_subscription_count() == 2, "the remote subscription to match")
    for i in range(5):
        pub.publish(std_msgs.String(f"hello {i}"))
    spin_until(graphs, lambda: len(got) == 5, "five messages across")
    assert [m.data for m in got] == [f"hello {i}" for i in range(5)]
    assert all(isinstance(m, std_msgs.String) for m in got)
    # The local subscriber got each message once, at once, the very object published.
    assert [m.data for m in got_local] == [f"hello {i}" for i in range(5)]
    for g in graphs:
        g.spin_once()
    assert len(got_local) == 5


def test_tokens_announce_the_graphs_nodes_and_endpoints(graphs, locator):
    a, b = graphs
    node = a.create_node("announcer")
    node.create_publisher(std_msgs.String, "/announced")
    node.create_service(std_srvs.Trigger, "~/init_finish", lambda req, resp: resp)
    settings = SessionSettings.from_flags(connect=[locator], listen=["tcp/127.0.0.1:0"])
    with ZenohSession(settings, domain_id=0) as probe:
        deadline = time.monotonic() + WAIT_S
        while True:
            view = probe.graph(timeout=2.0)
            pubs = view.endpoints_of("/announced", EntityKind.PUBLISHER)
            srvs = view.endpoints_of("/announcer/init_finish", EntityKind.SERVICE)
            if pubs and srvs:
                break
            assert time.monotonic() < deadline, "the tokens never appeared"
            time.sleep(0.05)
    assert pubs[0].node.name == "announcer" and pubs[0].ros_type == "std_msgs/msg/String"
    assert srvs[0].ros_type == "std_srvs/srv/Trigger"


def test_a_service_in_another_graph_answers_a_client_future(graphs):
    a, b = graphs
    server = a.create_node("server")
    seen = []

    def on_set(req, resp):
        seen.append(req.data)
        resp.success = True
        resp.message = f"got {req.data}"
        return resp

    server.create_service(std_srvs.SetBool, "~/enable", on_set)
    client = b.create_node("caller").create_client(std_srvs.SetBool, "/server/enable")
    spin_until(graphs, client.service_is_ready, "the server to be seen")
    future = client.call_async(std_srvs.SetBool.Request(data=False))
    spin_until(graphs, future.done, "the response")
    assert future.result().success is True and future.result().message == "got False"
    assert seen == [False]


def test_a_failing_service_fails_the_remote_call(graphs):
    a, b = graphs

    def broken(req, resp):
        raise ValueError("no such thing")

    a.create_node("broken").create_service(std_srvs.Trigger, "~/go", broken)
    client = b.create_node("caller2").create_client(std_srvs.Trigger, "/broken/go")
    spin_until(graphs, client.service_is_ready, "the server to be seen")
    future = client.call_async(std_srvs.Trigger.Request())
    spin_until(graphs, future.done, "the failure")
    with pytest.raises(GraphError, match="no such thing"):
        future.result()


def test_a_latched_state_reaches_a_late_remote_subscriber(graphs):
    a, b = graphs
    pub = a.create_node("state").create_publisher(std_msgs.String, "/latched", qos_profile_latched_state)
    pub.publish(std_msgs.String("the state"))
    got = []
    b.create_node("late").create_subscription(std_msgs.String, "/latched", got.append, qos_profile_latched_state)
    spin_until(graphs, lambda: got, "the kept message")
    assert got[-1].data == "the state"


def test_a_remote_publisher_going_away_is_reported_in_the_executor(locator):
    a, b = zenoh_graph(locator), zenoh_graph(locator)
    try:
        changes = []
        a.transport.watch_remote_publishers("/servo_controller", lambda who, alive: changes.append((who, alive)))
        pub_node = b.create_node("commander")
        pub_node.create_publisher(std_msgs.String, "/servo_controller")
        spin_until([a, b], lambda: any(alive for _, alive in changes), "the publisher to appear")
        b.close()
        spin_until([a], lambda: any(not alive for _, alive in changes), "the publisher to go")
        assert "/commander" in changes[-1][0]
    finally:
        a.close()
        b.close()


def test_a_latched_state_comes_once_to_a_subscriber_in_the_same_graph(graphs):
    a, b = graphs
    state = a.create_node("own_state")
    pub = state.create_publisher(std_msgs.String, "/own_latched", qos_profile_latched_state)
    pub.publish(std_msgs.String("first"))
    got = []
    a.create_node("own_reader").create_subscription(std_msgs.String, "/own_latched", got.append,
                                                    qos_profile_latched_state)
    remote = []
    b.create_node("remote_reader").create_subscription(std_msgs.String, "/own_latched", remote.append,
                                                       qos_profile_latched_state)
    spin_until(graphs, lambda: remote, "the remote reader's copy")  # by then our own history query came back too
    for _ in range(20):
        for g in graphs:
            g.spin_once()
        time.sleep(0.01)
    assert [m.data for m in got] == ["first"] and got[0] is not remote[0]
