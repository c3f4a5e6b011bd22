"""Other threads (a web server, a network transport) publish, call services and read state while a run
goes on; everything they ask for runs in the executor's thread."""

import threading
import time

import pytest

from armsight.graph import Graph, GraphError, ManualClock
from armsight.graph.messages import SetBool, String

THREADS = 4
MESSAGES = 150
CALLS = 60


def test_threads_hammer_publish_call_and_read_while_the_graph_runs():
    clock = ManualClock()
    g = Graph(clock)
    main = threading.get_ident()
    node = g.create_node("app")
    received: dict[int, list[int]] = {k: [] for k in range(THREADS)}
    wrong_thread = []
    state = {"enabled": 0, "ticks": 0}

    def on_cmd(msg: String) -> None:
        if threading.get_ident() != main:
            wrong_thread.append(msg.data)
        k, i = (int(v) for v in msg.data.split(":"))
        received[k].append(i)

    def enable(req, resp):
        if threading.get_ident() != main:
            wrong_thread.append("service")
        state["enabled"] += 1
        resp.success = bool(req.data)
        resp.message = str(state["enabled"])
        return resp

    node.create_subscription(String, "/cmd", on_cmd)
    node.create_service(SetBool, "~/enable", enable)
    node.create_timer(0.01, lambda: state.__setitem__("ticks", state["ticks"] + 1))

    results: dict[int, list] = {k: [] for k in range(THREADS)}
    reads: dict[int, list[int]] = {k: [] for k in range(THREADS)}
    errors = []

    def worker(k: int) -> None:
        try:
            futures = []
            for i in range(MESSAGES):
                futures.append(g.publish_threadsafe("/cmd", String(f"{k}:{i}")))
                if i % (MESSAGES // CALLS) == 0 and len(results[k]) < CALLS:
                    results[k].append(g.call_service_threadsafe("/app/enable", SetBool.Request(i % 2 == 0)))
                if i % 10 == 0:
                    reads[k].append(g.call_soon_threadsafe(lambda: state["ticks"]).result(timeout=30))
            for f in futures:
                f.result(timeout=30)
        except BaseException as exc:  # reported by the main thread
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(THREADS)]
    for t in threads:
        t.start()

    def slow_advance(dt: float) -> None:
        time.sleep(0.0002)  # let the workers in between spins
        clock.sleep(dt)

    g.run(until=1e6, advance=slow_advance, should_stop=lambda: not any(t.is_alive() for t in threads))
    for t in threads:
        t.join(timeout=30)
    g.spin_once()  # the last calls' futures complete at this spin
    assert errors == []
    assert wrong_thread == []
    for k in range(THREADS):
        # Every message of a thread arrived once, in the order it was sent.
        assert received[k] == list(range(MESSAGES))
        assert reads[k] == sorted(reads[k])  # the timer's count only grows
        for i, fut in enumerate(results[k]):
            resp = fut.result(timeout=30)
            assert resp.success == (i * (MESSAGES // CALLS) % 2 == 0)
    answers = sorted(int(f.result().message) for k in range(THREADS) for f in results[k])
    assert answers == list(range(1, state["enabled"] + 1))
    assert state["ticks"] > 0


def test_calls_from_threads_fail_once_the_graph_is_closed():
    g = Graph()
    g.create_node("app").create_service(SetBool, "~/enable", lambda req, resp: resp)
    pending = g.call_service_threadsafe("/app/enable", SetBool.Request(True))
    g.close()
    with pytest.raises(GraphError):
        pending.result(timeout=5)
    with pytest.raises(GraphError):
        g.call_soon_threadsafe(lambda: None)


def test_a_thread_publishing_the_wrong_type_gets_the_error():
    g = Graph()
    g.create_node("app").create_subscription(String, "/cmd", lambda m: None)
    fut = g.publish_threadsafe("/cmd", SetBool.Request(True))
    g.spin_once()
    with pytest.raises(GraphError):
        fut.result(timeout=5)
