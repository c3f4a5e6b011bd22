"""The dashboard's seat on the graph: a node of its own, created in the executor's thread, and every later
step (a new subscription, a snapshot of the state, a service call) sent in through the graph's thread-safe
entry. The web server's threads never touch the graph directly.

Images are kept one slot per topic (the latest message, overwritten); a waiting WebSocket is woken through
its event loop's ``call_soon_threadsafe`` and encodes whatever is latest when it gets round to it, so a slow
browser skips frames and nothing queues up.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import dataclasses
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np

from armsight.graph import Graph, LogRecord
from armsight.graph.futures import GraphError
from armsight.graph.qos import qos_profile_latched_state
from armsight.web.timeline import SortingTimeline, TrackingErrors

IMAGE_TYPE = "sensor_msgs/msg/Image"
SERVO_STATES = "/controller_manager/servo_states"
JOINT_STATES = "/controller_manager/joint_states"
CAMERA_INFO = "/depth_cam/rgb/camera_info"
LOG_KEEP = 500
ARRAY_LIMIT = 64  # longer arrays in /api/topics become a one-line summary, as `topic echo --no-arr`
CALL_TIMEOUT_S = 10.0
# the apps' plain state attributes the page shows (whichever an app has): what its services switch
APP_FLAGS = ("state", "entered", "enabled", "init_done", "placed", "skipped", "tracking", "target_labels",
             "target_color", "targets", "roi", "reselections")


def plain(msg: Any, array_limit: int | None = ARRAY_LIMIT) -> Any:
    """A message as plain data (JSON-ready): armsight.wire's conversion for messages, field by field for other
    dataclasses (an app's state)."""
    if hasattr(msg, "SPEC"):
        from armsight.wire.convert import to_dict

        return to_dict(msg, array_limit)
    if dataclasses.is_dataclass(msg) and not isinstance(msg, type):
        return {f.name: plain(getattr(msg, f.name), array_limit) for f in dataclasses.fields(msg)}
    if isinstance(msg, np.ndarray):
        if array_limit is not None and msg.size > array_limit:
            return f"<array {msg.dtype} shape {list(msg.shape)}>"
        return msg.tolist()
    if isinstance(msg, np.generic):
        return msg.item()
    if isinstance(msg, dict):
        return {str(k): plain(v, array_limit) for k, v in msg.items()}
    if isinstance(msg, list | tuple | deque):
        return [plain(v, array_limit) for v in msg]
    if isinstance(msg, float | int | str | bool) or msg is None:
        return msg
    return repr(msg)


class Slot:
    """The latest message of one topic and a count of how many arrived; waiters are woken, never queued."""

    def __init__(self) -> None:
        self.msg: Any = None
        self.count = 0
        self.wall = 0.0  # time.time() when the latest arrived (a frame's publication, in-process)
        self._waiters: set[tuple[asyncio.AbstractEventLoop, asyncio.Event]] = set()
        self._lock = threading.Lock()

    def put(self, msg: Any) -> None:  # the executor's thread
        with self._lock:
            self.msg = msg
            self.count += 1
            self.wall = time.time()
            waiters = list(self._waiters)
        for loop, event in waiters:
            try:
                loop.call_soon_threadsafe(event.set)
            except RuntimeError:  # that loop has closed
                pass

    def watch(self, loop: asyncio.AbstractEventLoop, event: asyncio.Event) -> None:
        with self._lock:
            self._waiters.add((loop, event))

    def unwatch(self, loop: asyncio.AbstractEventLoop, event: asyncio.Event) -> None:
        with self._lock:
            self._waiters.discard((loop, event))


class GraphBridge:
    """Create in the executor's thread (before the run spins, or from a thread-safe call); then use from any
    thread."""

    def __init__(self, graph: Graph, app: Any = None, node_name: str = "dashboard",
                 labels: list[str] | tuple[str, ...] = (), sim: Any = None, lab: Any = None,
                 lab_path: Any = None, remote: Any = None) -> None:
        self.graph = graph
        self.app = app
        self.labels = tuple(labels)  # what set_target may name (the workcell catalogue's block labels)
        self.sim = sim  # the run's SimControl under the simulator (armsight.bringup.sim_control), else None
        self.lab = lab  # the LAB thresholds the run uses (LabConfig; None: the tuner is off)
        self.lab_path = lab_path  # where the tuner saves them
        # Graphs elsewhere (armsight.web.remote.ZenohView: their topics and services by name, with types); their
        # apps' events and logs arrive as messages, kept in ``remote_app`` (an app's events, for the page).
        self.remote = remote
        self.remote_app = RemoteEvents() if remote is not None else None
        self._clients: dict[str, Any] = {}
        self.timeline = SortingTimeline()
        self.errors = TrackingErrors()
        self.node = graph.create_node(node_name)
        self.slots: dict[str, Slot] = {}
        self._subs: dict[str, Any] = {}
        self._lock = threading.Lock()
        self.logs: deque[tuple[int, dict[str, Any]]] = deque(maxlen=LOG_KEEP)
        self._log_seq = 0
        previous = graph.log_sink

        def sink(rec: LogRecord) -> None:
            if previous is not None:
                previous(rec)
            self._on_log(rec)

        graph.log_sink = sink
        self._subscribe_now(SERVO_STATES)
        self._subscribe_now(JOINT_STATES)
        self._subscribe_now(CAMERA_INFO)
        self._events_read = 0
        objects = graph.registry.topics.get(f"/{app.get_name()}/objects") if app is not None else None
        if objects is not None:  # a sorting app's detections: when each block was first seen
            self.node.create_subscription(objects.msg_type, objects.name,
                                          lambda m: self.timeline.on_objects(graph.clock.now(), m.objects))

    # ---------------------------------------------------------------- in the executor's thread

    def _on_log(self, rec: LogRecord) -> None:
        with self._lock:
            self._log_seq += 1
            self.logs.append((self._log_seq, {"stamp": round(rec.stamp, 3), "node": rec.node, "level": rec.level,
                                              "message": rec.message}))

    def _subscribe_now(self, topic: str) -> Slot | None:
        slot = self.slots.get(topic)
        if slot is not None:
            return slot
        entry = self.graph.registry.topics.get(topic)
        if entry is not None:
            msg_type = entry.msg_type
            # Latched topics keep their QoS, so that the latest state arrives at once.
            qos = entry.publishers[0].qos if entry.publishers else qos_profile_latched_state
        else:
            type_name = self.remote.topics().get(topic) if self.remote is not None else None
            if type_name is None:
                return None
            from armsight.graph.qos import qos_profile_latest_image
            from armsight.wire import message_class

            msg_type = message_class(type_name)
            qos = qos_profile_latest_image if type_name == IMAGE_TYPE else 10
        slot = Slot()
        self._subs[topic] = self.node.create_subscription(msg_type, topic, slot.put, qos)
        self.slots[topic] = slot
        return slot

    def _follow_remote(self) -> None:
        """Graphs elsewhere come and go: their arm's states, apps' events and logs once they appear."""
        for topic in (SERVO_STATES, JOINT_STATES, CAMERA_INFO):
            if topic not in self.slots:
                self._subscribe_now(topic)
        for topic, type_name in self.remote.topics().items():
            if topic in self._subs:
                continue
            if type_name == "armsight_msgs/msg/Event":
                self._subs[topic] = self.node.create_subscription(self._type(type_name), topic,
                                                                  self.remote_app.on_event, 100)
            elif type_name == "armsight_msgs/msg/ObjectsInfo" and topic.endswith("/objects"):
                def seen(m: Any) -> None:
                    self.timeline.on_objects(_seconds(m.header.stamp), m.objects)

                self._subs[topic] = self.node.create_subscription(self._type(type_name), topic, seen)
            elif topic == "/rosout" and type_name == "rcl_interfaces/msg/Log":
                self._subs[topic] = self.node.create_subscription(self._type(type_name), topic, self._on_rosout, 100)

    @staticmethod
    def _type(type_name: str) -> type:
        from armsight.wire import message_class

        return message_class(type_name)

    def _on_rosout(self, msg: Any) -> None:
        level = LOG_LEVELS.get(int(msg.level), str(msg.level))
        with self._lock:
            self._log_seq += 1
            self.logs.append((self._log_seq, {"stamp": round(_seconds(msg.stamp), 3), "node": msg.name,
                                              "level": level, "message": msg.msg}))

    def _now(self) -> float:
        """The run's time: this graph's clock, or for graphs elsewhere their arm's latest joint-state stamp."""
        if self.remote is not None:
            slot = self.slots.get(JOINT_STATES)
            if slot is not None and slot.msg is not None:
                return _seconds(slot.msg.header.stamp)
            return 0.0
        return float(self.graph.clock.now())

    def _image_size(self) -> tuple[int, int] | None:
        slot = self.slots.get(CAMERA_INFO)
        if slot is None or slot.msg is None:
            return None
        return int(slot.msg.width), int(slot.msg.height)

    def _tool_pose(self) -> dict[str, Any] | None:
        """Forward kinematics of the read-back pulses (the app's robot profile)."""
        from armsight.robot.kinematics import forward_kinematics_pulses

        pulses = self.app.arm_pulses() if self.app is not None and hasattr(self.app, "arm_pulses") else None
        if pulses is None:
            return None
        pose = forward_kinematics_pulses(pulses, self.app.profile)
        return {"position": [round(float(v), 4) for v in pose.position], "pitch_deg": round(pose.pitch_deg, 1),
                "roll_deg": round(pose.roll_deg, 1), "yaw_deg": round(pose.yaw_deg, 1)}

    def _follow_app(self) -> None:
        """The plots' data from what the app reported since the last look."""
        if self.remote is not None:
            self._follow_remote()
        app = self.app if self.app is not None else self.remote_app
        if app is None:
            return
        total = int(getattr(app, "events_total", 0))
        fresh = min(max(0, total - self._events_read), len(app.events))
        self._events_read = total
        for e in list(app.events)[len(app.events) - fresh:] if fresh else []:
            self.timeline.on_event(e)
        state = getattr(app, "state", None)
        if state is not None and hasattr(state, "records"):
            self.errors.update(state, self._image_size())

    def _state_now(self, since_log: int, since_event: int, since_error: int = 0) -> dict[str, Any]:
        self._follow_app()
        arm: dict[str, Any] = {}
        for key, topic in (("servo_states", SERVO_STATES), ("joint_states", JOINT_STATES)):
            slot = self.slots.get(topic)
            if slot is not None and slot.msg is not None:
                arm[key] = plain(slot.msg)
        tool = self._tool_pose()
        if tool is not None:
            arm["tool_pose"] = tool
        events: list[dict[str, Any]] = []
        total = since_event
        app_state: dict[str, Any] = {}
        app = self.app if self.app is not None else self.remote_app
        if app is not None and app.events_total:
            total = int(app.events_total)
            fresh = min(max(0, total - since_event), len(app.events))
            events = [plain(e) for e in list(app.events)[len(app.events) - fresh:]] if fresh else []
        if app is self.remote_app and app is not None and app.events_total:
            app_state = {"name": app.get_name(), "events_total": total, "state": {},
                         "event_counts": dict(app.event_counts)}
        if self.app is not None:
            # plain switches and labels only (a tracking app's ``state`` is its per-frame record)
            flags = {k: getattr(self.app, k) for k in APP_FLAGS if hasattr(self.app, k)}
            flags = {k: v for k, v in flags.items() if not dataclasses.is_dataclass(v)}
            records = getattr(getattr(self.app, "state", None), "records", None)
            if records:  # a tracking app: where its target is in the latest frame (None: lost)
                center = records[-1].center
                flags["target"] = None if center is None else [round(float(v), 1) for v in center]
            app_state = {"name": self.app.get_name(), "events_total": total,
                         "state": {k: plain(v) for k, v in flags.items()},
                         "event_counts": plain(dict(getattr(self.app, "event_counts", {})))}
        with self._lock:
            logs = [r for seq, r in self.logs if seq > since_log]
            log_seq = self._log_seq
        snap = {"t": round(self._now(), 3), "arm": arm, "app": app_state, "events": events,
                "event_seq": total, "logs": logs, "log_seq": log_seq,
                "tracking_error": self.errors.since(since_error), "error_seq": self.errors.seq}
        if self.timeline.blocks:
            snap["timeline"] = self.timeline.rows()
        if self.sim is not None:
            snap["sim"] = self.sim.status()
        return snap

    # ---------------------------------------------------------------- from any thread

    def run_in_graph(self, fn: Callable[[], Any]) -> concurrent.futures.Future:
        return self.graph.call_soon_threadsafe(fn)

    def _describe_now(self) -> dict[str, Any]:
        d = self.graph.describe()
        if self.remote is None:
            return d
        topics = {t["name"]: t for t in d["topics"]}
        for name, type_name in self.remote.topics().items():
            topics.setdefault(name, {"name": name, "type": type_name})
        services = {s["name"]: s for s in d["services"]}
        for name, (type_name, node) in self.remote.services().items():
            services.setdefault(name, {"name": name, "type": type_name, "node": node})
        return {**d, "nodes": sorted(set(d["nodes"]) | set(self.remote.nodes())),
                "topics": [topics[k] for k in sorted(topics)], "services": [services[k] for k in sorted(services)]}

    def describe(self) -> concurrent.futures.Future:
        return self.run_in_graph(self._describe_now)

    def subscribe(self, topic: str) -> concurrent.futures.Future:
        """A future of the topic's Slot (None: no such topic)."""
        slot = self.slots.get(topic)
        if slot is not None:
            done: concurrent.futures.Future = concurrent.futures.Future()
            done.set_result(slot)
            return done
        return self.run_in_graph(lambda: self._subscribe_now(topic))

    def state(self, since_log: int = 0, since_event: int = 0, since_error: int = 0) -> concurrent.futures.Future:
        return self.run_in_graph(lambda: self._state_now(since_log, since_event, since_error))

    def use_lab(self, cfg: Any) -> concurrent.futures.Future:
        """The run goes on with these thresholds (the app's ``use_lab_config``); the future says whether the
        app took them."""
        def apply() -> bool:
            self.lab = cfg
            hook = getattr(self.app, "use_lab_config", None)
            return bool(hook(cfg)) if callable(hook) else False

        return self.run_in_graph(apply)

    def service_type(self, name: str) -> concurrent.futures.Future:
        def find() -> Any:
            entry = self.graph.registry.services.get(name)
            if entry is not None:
                return entry.srv_type
            found = self.remote.services().get(name) if self.remote is not None else None
            if found is None:
                return None
            from armsight.wire.registry import service_class

            return service_class(found[0])

        return self.run_in_graph(find)

    def call_service(self, name: str, request: Any) -> concurrent.futures.Future:
        if self.remote is None:
            return self.graph.call_service_threadsafe(name, request)
        outer: concurrent.futures.Future = concurrent.futures.Future()

        def send() -> None:
            # A service of another graph: through a client of the dashboard's node (one per service).
            if name in self.graph.registry.services:
                inner = self.graph.call_service_async(name, request)
            else:
                client = self._clients.get(name)
                if client is None:
                    from armsight.wire.registry import service_class

                    found = self.remote.services().get(name)
                    if found is None:
                        raise GraphError(f"no service {name}")
                    srv_type = service_class(found[0])
                    client = self._clients[name] = self.node.create_client(srv_type, name)
                inner = client.call_async(request)

            def done(f: Any) -> None:
                if not outer.set_running_or_notify_cancel():
                    return
                if f.exception() is not None:
                    outer.set_exception(f.exception())
                else:
                    outer.set_result(f.result())

            inner.add_done_callback(done)

        sent = self.run_in_graph(send)
        sent.add_done_callback(lambda f: outer.set_exception(f.exception())
                               if f.exception() is not None and not outer.done() else None)
        return outer


LOG_LEVELS = {10: "DEBUG", 20: "INFO", 30: "WARN", 40: "ERROR", 50: "FATAL"}


def _seconds(stamp: Any) -> float:
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


class RemoteEvents:
    """The events of apps elsewhere (their ``~/events`` topics), kept as an app keeps its own."""

    def __init__(self) -> None:
        from collections import Counter

        self.events: deque[dict[str, Any]] = deque(maxlen=1000)
        self.events_total = 0
        self.event_counts: Counter[str] = Counter()
        self.apps: set[str] = set()

    def get_name(self) -> str:
        return ", ".join(sorted(self.apps)) or "remote"

    def on_event(self, msg: Any) -> None:
        record = {"t": round(_seconds(msg.stamp), 3), "app": msg.app, "event": msg.event, **msg.fields()}
        self.apps.add(msg.app)
        self.events.append(record)
        self.events_total += 1
        self.event_counts[msg.event] += 1
