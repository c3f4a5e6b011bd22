import pytest

from armsight.graph import Future, Graph, GraphError, ManualClock
from armsight.graph.messages import SetBool, String, Trigger


def _served(g):
    srv = g.create_node("srv")
    calls = []

    def enable(req, resp):
        calls.append(req.data)
        resp.success = bool(req.data)
        resp.message = f"call {len(calls)}"
        return resp

    srv.create_service(SetBool, "~/enable", enable)
    return calls


def test_call_async_completes_at_a_later_spin_not_inside_the_call():
    g = Graph()
    calls = _served(g)
    client = g.create_node("cli").create_client(SetBool, "/srv/enable")
    fut = client.call_async(SetBool.Request(True))
    assert not fut.done() and calls == []
    g.spin_once()
    assert fut.done() and fut.result().success and calls == [True]


def test_a_task_awaits_a_future_and_gets_the_response_without_simulated_time_passing():
    clock = ManualClock()
    g = Graph(clock)
    _served(g)
    n = g.create_node("cli")
    client = n.create_client(SetBool, "/srv/enable")
    trace = []

    def seq():
        yield 0.25
        resp = yield client.call_async(SetBool.Request(True))
        trace.append((round(clock.now(), 6), resp.success, resp.message))
        fut = client.call_async(SetBool.Request(False))
        yield fut
        trace.append((round(clock.now(), 6), fut.result().success, fut.result().message))
        return "done"

    task = n.create_task(seq())
    g.run(until=1.0)
    assert trace == [(0.25, True, "call 1"), (0.25, False, "call 2")]
    assert task.done and task.result == "done"


def test_what_a_service_raises_is_raised_at_the_tasks_yield():
    g = Graph()
    srv = g.create_node("srv")

    def broken(req, resp):
        raise ValueError("no")

    srv.create_service(Trigger, "~/broken", broken)
    n = g.create_node("cli")
    client = n.create_client(Trigger, "/srv/broken")
    missing = n.create_client(Trigger, "/srv/missing")
    caught = []

    def seq():
        try:
            yield client.call_async(Trigger.Request())
        except ValueError as exc:
            caught.append(str(exc))
        try:
            yield missing.call_async(Trigger.Request())
        except GraphError as exc:
            caught.append(str(exc))

    n.create_task(seq())
    g.run(until=0.1)
    assert caught == ["no", "no service /srv/missing"]


def test_done_callbacks_run_in_order_and_at_once_when_already_done():
    g = Graph()
    _served(g)
    client = g.create_node("cli").create_client(SetBool, "/srv/enable")
    fut = client.call_async(SetBool.Request(True))
    seen = []
    fut.add_done_callback(lambda f: seen.append(("a", f.result().message)))
    fut.add_done_callback(lambda f: seen.append(("b", f.result().success)))
    with pytest.raises(GraphError):
        fut.result()
    g.spin_once()
    fut.add_done_callback(lambda f: seen.append(("late", f.done())))
    assert seen == [("a", "call 1"), ("b", True), ("late", True)]


def test_a_blocking_call_inside_a_callback_is_refused():
    clock = ManualClock()
    g = Graph(clock)
    _served(g)
    n = g.create_node("cli")
    client = n.create_client(SetBool, "/srv/enable")
    errors = []

    def tick():
        try:
            client.call(SetBool.Request(True))
        except GraphError as exc:
            errors.append(str(exc))

    n.create_timer(0.1, tick)
    g.run(until=0.15)
    assert errors and "call_async" in errors[0]
    # Outside every callback it still works (a test, a script before the run).
    assert client.call(SetBool.Request(True)).success


def test_futures_cancel_and_report_state():
    f = Future()
    assert not f.done() and f.cancel() and f.cancelled() and f.done()
    with pytest.raises(GraphError):
        f.result()
    f2 = Future()
    f2.set_result(3)
    assert not f2.cancel() and f2.result() == 3


def test_a_timer_behind_by_whole_periods_skips_them():
    clock = ManualClock()
    g = Graph(clock)
    n = g.create_node("n")
    fired = []

    def slow():
        fired.append(round(clock.now(), 6))
        if len(fired) == 1:
            clock.sleep(0.35)  # a callback that took 3.5 periods of a wall clock

    n.create_timer(0.1, slow)
    g.run(until=0.75)
    # The missed periods (0.2, 0.3, 0.4) collapse into one late call, then the timer is back on its grid.
    assert fired == [0.1, 0.45, 0.5, 0.6, 0.7]


def test_late_latched_subscriber_gets_the_last_message_at_the_next_spin():
    from armsight.graph import qos_profile_latched_state

    g = Graph()
    a = g.create_node("a")
    pub = a.create_publisher(String, "/state", qos_profile_latched_state)
    pub.publish(String("one"))
    pub.publish(String("two"))
    got, volatile = [], []
    b = g.create_node("b")
    b.create_subscription(String, "/state", lambda m: got.append(m.data), qos_profile_latched_state)
    b.create_subscription(String, "/state", lambda m: volatile.append(m.data))
    assert got == []
    g.spin_once()
    assert got == ["two"] and volatile == []
    pub.publish(String("three"))
    assert got == ["two", "three"] and volatile == ["three"]
