import pytest

from armsight.graph import Graph, GraphError, ManualClock, resolve_name
from armsight.graph.messages import Header, ServosPosition, SetBool, String, Trigger


def test_names_resolve_like_ros2():
    assert resolve_name("servo_controller") == "/servo_controller"
    assert resolve_name("/depth_cam/rgb/image_raw") == "/depth_cam/rgb/image_raw"
    assert resolve_name("~/enter", "color_sorting") == "/color_sorting/enter"
    with pytest.raises(GraphError):
        resolve_name("~/enter")


def test_publish_delivers_in_publish_order_without_nesting():
    g = Graph()
    a, b = g.create_node("a"), g.create_node("b")
    seen = []
    pub_x = a.create_publisher(String, "x")
    pub_y = a.create_publisher(String, "y")

    def on_x(msg):
        seen.append(("x-start", msg.data))
        pub_y.publish(String(msg.data + "!"))  # queued until this delivery ends
        seen.append(("x-end", msg.data))

    b.create_subscription(String, "x", on_x)
    b.create_subscription(String, "y", lambda m: seen.append(("y", m.data)))
    pub_x.publish(String("1"))
    assert seen == [("x-start", "1"), ("x-end", "1"), ("y", "1!")]
    assert pub_x.get_subscription_count() == 1


def test_topic_type_is_fixed_and_checked():
    g = Graph()
    n = g.create_node("n")
    pub = n.create_publisher(String, "t")
    with pytest.raises(GraphError):
        n.create_subscription(ServosPosition, "t", print)
    with pytest.raises(GraphError):
        pub.publish(ServosPosition.of_pulses(1.0, [(1, 500)]))


def test_private_services_and_clients():
    g = Graph()
    app = g.create_node("color_sorting")
    state = {}

    def enable(req, resp):
        state["on"] = req.data
        resp.success = True
        return resp

    app.create_service(SetBool, "~/enable_sorting", enable)
    app.create_service(Trigger, "~/enter", lambda req, resp: Trigger.Response(True, "entered"))
    client = g.create_node("ui").create_client(SetBool, "/color_sorting/enable_sorting")
    assert client.wait_for_service()
    assert client.call(SetBool.Request(True)).success and state["on"] is True
    assert g.call_service("/color_sorting/enter", Trigger.Request()).message == "entered"
    with pytest.raises(GraphError):
        g.call_service("/nobody/here", Trigger.Request())


def test_timers_fire_on_the_clock_in_order():
    clock = ManualClock()
    g = Graph(clock)
    n = g.create_node("n")
    fired = []
    n.create_timer(0.1, lambda: fired.append(("fast", round(clock.now(), 6))))
    n.create_timer(0.25, lambda: fired.append(("slow", round(clock.now(), 6))))
    g.run(until=0.5)
    # Equal due times fire in the order they were scheduled.
    assert fired == [("fast", 0.1), ("fast", 0.2), ("slow", 0.25), ("fast", 0.3), ("fast", 0.4),
                     ("slow", 0.5), ("fast", 0.5)]
    assert clock.now() == pytest.approx(0.5)


def test_cancelled_timer_stops():
    g = Graph()
    n = g.create_node("n")
    count = []
    t = n.create_timer(0.1, lambda: count.append(1))
    g.run(until=0.35)
    t.cancel()
    g.run(until=1.0)
    assert len(count) == 3


def test_tasks_wait_for_time_and_conditions():
    clock = ManualClock()
    g = Graph(clock)
    n = g.create_node("n")
    flag = {"go": False}
    trace = []

    def seq():
        trace.append(("start", clock.now()))
        yield 0.5
        trace.append(("slept", round(clock.now(), 6)))
        yield lambda: flag["go"]
        trace.append(("went", round(clock.now(), 6)))
        return "done"

    def setter():
        flag["go"] = True

    task = n.create_task(seq())
    n.create_timer(0.8, setter)
    g.run(until=2.0)
    assert trace[1] == ("slept", 0.5)
    assert trace[2] == ("went", 0.8)
    assert task.done and task.result == "done"


def test_shutdown_stops_the_run():
    clock = ManualClock()
    g = Graph(clock)
    n = g.create_node("n")
    n.create_timer(0.1, lambda: g.shutdown("enough") if clock.now() > 0.25 else None)
    g.run(until=10.0)
    assert not g.ok() and g.shutdown_reason == "enough"
    assert clock.now() == pytest.approx(0.3)


class SteppingClock:
    """A clock that only moves in whole 2 ms steps, as a physics engine does."""

    def __init__(self):
        self.steps = 0

    def now(self):
        return self.steps * 0.002

    def sleep(self, s):
        self.steps += int(s / 0.002)


def test_run_copes_with_a_stepping_clock():
    clock = SteppingClock()
    g = Graph(clock)
    n = g.create_node("n")
    stamps = []
    n.create_timer(1 / 30, lambda: stamps.append(clock.now()))
    g.run(until=1.0)
    assert 29 <= len(stamps) <= 31
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))


def test_logs_are_stamped_and_kept():
    clock = ManualClock(2.5)
    records = []
    g = Graph(clock, log_sink=records.append)
    g.create_node("app").get_logger().info("hello")
    assert records[0].stamp == 2.5 and records[0].node == "app" and "hello" in records[0].format()
    assert list(g.log) == records


def test_header_defaults():
    assert Header().stamp_s == 0.0 and Header().frame_id == ""
    assert ServosPosition.of_pulses(0.5, [(1, 500.4)]).pulses() == [(1, 500)]


def test_the_log_is_bounded_and_its_counts_exact():
    g = Graph(log_keep=50)
    log = g.create_node("app").get_logger()
    for i in range(120):
        (log.warning if i % 3 == 0 else log.info)(f"line {i}")
    assert len(g.log) == 50 and g.log[-1].message == "line 119" and g.log[0].message == "line 70"
    assert g.log_counts == {"WARN": 40, "INFO": 80}
