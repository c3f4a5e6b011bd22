"""The wait for the world's nodes (--robot remote, --robot ros2): live, two sessions through a router on
127.0.0.1 (a free port). Each init_finish is called until it answers success, in order; a server that is
not there, or says ``success: false`` for ever, ends in the caller's error naming it."""

import threading

import pytest

from armsight.bringup.init_finish_wait import TRIGGER, wait_init_finish, wait_until
from armsight.errors import ConfigError
from armsight.transport.zenoh.config import SessionSettings
from armsight.transport.zenoh.liveliness import EntityKind
from armsight.transport.zenoh.router import ZenohRouter
from armsight.transport.zenoh.session import ZenohSession
from armsight.wire import serialize, service_class, type_hash

SRV = service_class(TRIGGER)
WAIT_S = 60.0  # generous: a loaded machine; nothing here is timed


@pytest.fixture(scope="module")
def sessions():
    with ZenohRouter(["tcp/127.0.0.1:0"]) as router:
        (locator,) = router.locators()
        settings = SessionSettings.from_flags(connect=[locator], listen=["tcp/127.0.0.1:0"])
        world, app = ZenohSession(settings), ZenohSession(settings)
        try:
            wait_until("both sessions on the router", lambda: router.zid in world.routers() and
                       router.zid in app.routers(), WAIT_S, lambda _: None, lambda: AssertionError("no router"))
            yield world, app
        finally:
            world.close()
            app.close()


class Server:
    """An init_finish that answers ``success: false`` ``refusals`` times, then true; every call counted."""

    def __init__(self, session: ZenohSession, node_name: str, refusals: int) -> None:
        self.node = session.create_node(node_name)
        self.calls = 0
        self.refusals = refusals
        self._arrived = threading.Event()
        self._stop = threading.Event()
        self.server = self.node.create_service(f"/{node_name}/init_finish", TRIGGER, type_hash(TRIGGER),
                                               self._arrived.set)
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        while not self._stop.is_set():
            self._arrived.wait(0.1)
            self._arrived.clear()
            while (request := self.server.take_request()) is not None:
                self.calls += 1
                ok = self.calls > self.refusals
                request.respond(serialize(SRV.Response(ok, "ready" if ok else "starting")))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        self.node.close()


def test_each_init_finish_is_called_until_it_answers_success(sessions):
    world, app = sessions
    names = ("/controller_manager/init_finish", "/kinematics/init_finish")
    clients_seen: set[str] = set()
    watcher = world.watch_graph(lambda info, alive: clients_seen.add(info.name) if alive and getattr(
        info, "kind", None) is EntityKind.CLIENT else None)
    first, second = Server(world, "controller_manager", 2), Server(world, "kinematics", 0)
    node = app.create_node("waiter")
    try:
        wait_init_finish(node, names, WAIT_S, lambda _: None, lambda name: AssertionError(name))
        assert first.calls == 3  # two refusals, then the success it waited for
        assert second.calls == 1
        # the clients it made (seen by the world's side) went with the wait: their liveliness tokens are gone
        wait_until("the clients' tokens", lambda: clients_seen >= set(names), WAIT_S, lambda _: None,
                   lambda: AssertionError(f"saw clients {clients_seen}"))
        wait_until("the clients' tokens to go", lambda: not any(
            watcher.snapshot().endpoints_of(name, EntityKind.CLIENT) for name in names),
            WAIT_S, lambda _: None, lambda: AssertionError("init_finish clients left behind"))
    finally:
        watcher.close()
        node.close()
        first.close()
        second.close()


@pytest.mark.parametrize("refuser", [True, False], ids=["says-false", "missing"])
def test_a_server_that_never_says_success_or_is_missing_ends_in_the_callers_error(sessions, refuser):
    world, app = sessions
    name = "/refuser/init_finish" if refuser else "/nobody/init_finish"
    refusing = Server(world, "refuser", 10**9) if refuser else None
    node = app.create_node("waiter")
    said: list[str] = []
    try:
        with pytest.raises(ConfigError, match=name):
            wait_init_finish(node, [name], 1.5, said.append,
                             lambda n: ConfigError(f"{n} did not answer", key="--robot", value="remote"))
        assert said == [f"waiting for {name} (at most 1.5 s)"]
        if refusing is not None:
            assert refusing.calls >= 1  # it was reached and said no, not missed
    finally:
        node.close()
        if refusing is not None:
            refusing.close()


def test_wait_until_says_once_and_raises_the_callers_error():
    said: list[str] = []
    with pytest.raises(TimeoutError, match="gone"):
        wait_until("the thing", lambda: False, 1.2, said.append, lambda: TimeoutError("gone"))
    assert said == ["waiting for the thing (at most 1.2 s)"]
    calls = iter([False, False, True])
    wait_until("the other", lambda: next(calls), 30.0, said.append, lambda: TimeoutError("never"))
    assert said == ["waiting for the thing (at most 1.2 s)"]  # ready on the third poll: nothing more said
