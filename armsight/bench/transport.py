"""The Zenoh transport between two processes: armsight bench transport [--json].

The bench starts a router on a free 127.0.0.1 port and a second process (the "camera" peer) that joins it;
the two peers then talk directly over loopback, as rmw_zenoh's peers do. Everything is rmw_zenoh's wire
format: CDR payloads, the attachment, liveliness tokens, camera QoS (best effort, keep last 1).

- ``image_msgs_per_s``: 640x480 bgr8 frames the receiving app takes and deserializes per second while the
  camera peer serializes and publishes them back to back (goal >= 300). Best effort, keep last 1: what the
  app is too slow to take is pushed out (``image_dropped``), as a camera frame should be. A burst of which
  the app took fewer than two frames (it was starved throughout) is sent again: ``image_bursts`` says how
  many were sent, the figures are the last one's.
- ``image_latency_ms_p50`` / ``_p99``: from just before the sender serializes a frame (its header stamp, wall
  clock; one machine, one clock) to the receiver having deserialized it, frames paced at ``--rate`` (goal
  p50 <= 2 ms).
- ``service_roundtrip_ms_p50`` / ``_p99``: a ``std_srvs/srv/SetBool`` call from this process answered by the
  other one, sequentially (goal p50 <= 1 ms).
- ``cpu_ms_per_image``: CPU time (user + system) of both processes during the throughput run, router
  included (it is in this process), per frame received.

Between processes on one machine a frame travels in Zenoh shared memory (the sending session's pool, see
:mod:`armsight.transport.zenoh.session`; ``image_sent_shared_memory`` counts them, warm-up included): the
copies left are serializing the frame, putting it into the pool and taking it out on the other side.
"""

from __future__ import annotations

import argparse
import multiprocessing
import statistics
import threading
import time
from typing import Any

from armsight.figures import print_figures

IMAGE_TOPIC = "/bench/image_raw"
SERVICE = "/bench/set_flag"
WAIT_S = 30.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--images", type=int, default=600, help="frames sent back to back (default 600)")
    parser.add_argument("--latency-samples", type=int, default=300,
                        help="paced frames for the latency figures (default 300)")
    parser.add_argument("--rate", type=float, default=100.0, help="frames a second when paced (default 100)")
    parser.add_argument("--calls", type=int, default=500, help="service calls (default 500)")


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    index = min(len(ordered) - 1, max(0, round(q / 100 * (len(ordered) - 1))))
    return ordered[index]


def _settings(endpoint: str):
    from armsight.transport.zenoh.config import SessionSettings

    return SessionSettings.from_flags(connect=[endpoint], listen=["tcp/127.0.0.1:0"])


def _camera_peer(endpoint: str, conn) -> None:
    """The other process: publishes frames on command and serves SetBool until told to stop."""
    import numpy as np

    from armsight.transport.zenoh.qos import IMAGE_QOS
    from armsight.transport.zenoh.session import ZenohSession
    from armsight.wire import deserialize, serialize, type_hash
    from armsight.wire.image import image_from_array
    from armsight.wire.msgs.builtin_interfaces import Time
    from armsight.wire.msgs.std_srvs import SetBool

    with ZenohSession(_settings(endpoint)) as session:
        node = session.create_node("bench_camera")
        pub = node.create_publisher(IMAGE_TOPIC, "sensor_msgs/msg/Image", type_hash("sensor_msgs/msg/Image"),
                                    IMAGE_QOS)
        wake = threading.Event()
        server = node.create_service(SERVICE, "std_srvs/srv/SetBool", type_hash("std_srvs/srv/SetBool"), wake.set)
        stop = threading.Event()

        def serve() -> None:
            while not stop.is_set():
                wake.wait(0.1)
                wake.clear()
                while (request := server.take_request()) is not None:
                    flag = deserialize(request.payload, "std_srvs/srv/SetBool_Request").data
                    request.respond(serialize(SetBool.Response(True, "on" if flag else "off")))

        threading.Thread(target=serve, daemon=True).start()
        rng = np.random.default_rng(0)
        image = image_from_array(rng.integers(0, 256, (480, 640, 3), dtype=np.uint8), "bgr8",
                                 frame_id="depth_cam_rgb_frame")
        conn.send(("ready",))
        while True:
            command = conn.recv()
            if command[0] == "stop":
                break
            _, count, rate = command
            deadline = time.monotonic() + WAIT_S
            while not pub.has_subscribers() and time.monotonic() < deadline:
                time.sleep(0.01)
            cpu0 = time.process_time()
            period = 0.0 if rate <= 0 else 1.0 / rate
            next_at = time.monotonic()
            for _ in range(count):
                image.header.stamp = Time.from_seconds(time.time())
                pub.publish(serialize(image))
                if period:
                    next_at += period
                    time.sleep(max(0.0, next_at - time.monotonic()))
            conn.send(("sent", count, time.process_time() - cpu0, session._shared_memory.shared))
        stop.set()


class _Receiver:
    """This process's side: a subscription drained on the main thread, as an app takes frames."""

    def __init__(self, node) -> None:
        from armsight.transport.zenoh.qos import IMAGE_QOS
        from armsight.wire import type_hash

        self._wake = threading.Event()
        self.shared = 0
        self.sub = node.create_subscription(IMAGE_TOPIC, "sensor_msgs/msg/Image", type_hash("sensor_msgs/msg/Image"),
                                            IMAGE_QOS, self._wake.set)

    def run(self, conn, count: int, rate: float) -> tuple[list[float], list[float], float]:
        """Asks for ``count`` frames; returns arrival times (s), latencies (ms), the sender's CPU (s). The
        sender's count of frames sent from shared memory so far is left in ``shared``."""
        from armsight.wire import deserialize
        from armsight.wire.image import image_array

        conn.send(("send", count, rate))
        arrivals: list[float] = []
        latencies: list[float] = []
        sender_cpu = None
        quiet_since = time.monotonic()
        while True:
            self._wake.wait(0.05)
            self._wake.clear()
            got = False
            while (msg := self.sub.take()) is not None:
                image = deserialize(msg.payload, "sensor_msgs/msg/Image")
                image_array(image)
                now = time.time()
                arrivals.append(time.perf_counter())
                latencies.append((now - image.header.stamp.to_seconds()) * 1e3)
                got = True
            if got:
                quiet_since = time.monotonic()
            if sender_cpu is None and conn.poll():
                _, _, sender_cpu, self.shared = conn.recv()
            # Done when the sender has finished and nothing more came for a moment (drops never arrive).
            if sender_cpu is not None and (len(arrivals) >= count or time.monotonic() - quiet_since > 0.5):
                return arrivals, latencies, sender_cpu


def run(images: int = 600, latency_samples: int = 300, rate: float = 100.0, calls: int = 500) -> dict[str, Any]:
    from armsight.transport.zenoh.router import ZenohRouter
    from armsight.transport.zenoh.session import ZenohSession
    from armsight.wire import deserialize, serialize, type_hash
    from armsight.wire.msgs.std_srvs import SetBool

    ctx = multiprocessing.get_context("spawn")
    with ZenohRouter(["tcp/127.0.0.1:0"]) as router:
        (endpoint,) = router.locators()
        here, there = ctx.Pipe()
        peer = ctx.Process(target=_camera_peer, args=(endpoint, there), daemon=True)
        peer.start()
        try:
            if not here.poll(WAIT_S * 2):
                raise RuntimeError("the bench's camera peer did not start")
            here.recv()
            with ZenohSession(_settings(endpoint)) as session:
                node = session.create_node("bench_app")
                receiver = _Receiver(node)
                client = node.create_client(SERVICE, "std_srvs/srv/SetBool", type_hash("std_srvs/srv/SetBool"))
                deadline = time.monotonic() + WAIT_S
                while not client.service_is_ready():
                    if time.monotonic() > deadline:
                        raise RuntimeError("the bench's service never appeared")
                    time.sleep(0.01)
                receiver.run(here, 30, 0.0)  # warm-up: links, routes, the codec

                # A rate needs two frames taken. Best effort, keep last 1 promises only the last of a burst, and
                # a receiver starved through a whole short burst (a loaded machine) takes just that one: such a
                # burst measures nothing, and another is sent (``image_bursts`` counts them).
                bursts, deadline = 0, time.monotonic() + WAIT_S
                while True:
                    bursts += 1
                    cpu0 = time.process_time()
                    arrivals, _, sender_cpu = receiver.run(here, images, 0.0)
                    receiver_cpu = time.process_time() - cpu0
                    if len(arrivals) > 1 or time.monotonic() > deadline:
                        break
                span = arrivals[-1] - arrivals[0] if len(arrivals) > 1 else float("nan")

                _, latencies, _ = receiver.run(here, latency_samples, rate)

                roundtrips = []
                for i in range(calls + 20):
                    t0 = time.perf_counter()
                    reply = client.call(serialize(SetBool.Request(bool(i % 2))))
                    dt = (time.perf_counter() - t0) * 1e3
                    if not deserialize(reply.payload, "std_srvs/srv/SetBool_Response").success:
                        raise RuntimeError("the bench's service failed")
                    if i >= 20:  # the first calls warm up
                        roundtrips.append(dt)
            here.send(("stop",))
            peer.join(WAIT_S)
        finally:
            if peer.is_alive():
                peer.kill()
                peer.join()
    figures: dict[str, Any] = {
        "image_msgs_per_s": (len(arrivals) - 1) / span if len(arrivals) > 1 else 0.0,
        "image_latency_ms_p50": statistics.median(latencies) if latencies else float("nan"),
        "image_latency_ms_p99": _percentile(latencies, 99),
        "service_roundtrip_ms_p50": statistics.median(roundtrips),
        "service_roundtrip_ms_p99": _percentile(roundtrips, 99),
        "cpu_ms_per_image": (sender_cpu + receiver_cpu) * 1e3 / max(1, len(arrivals)),
        "image_sent": images,
        "image_received": len(arrivals),
        "image_dropped": images - len(arrivals),
        "image_bursts": bursts,
        "latency_frames_received": len(latencies),
        "service_calls": len(roundtrips),
        # How many of every frame sent went through the sender's shared-memory pool (the rest: a plain copy).
        "image_sent_shared_memory": receiver.shared,
    }
    return {k: round(v, 4) if isinstance(v, float) else v for k, v in figures.items()}


def main(args: argparse.Namespace) -> int:
    from armsight.errors import ConfigError

    for key, value in (("--images", args.images), ("--latency-samples", args.latency_samples),
                       ("--calls", args.calls)):
        if value < 2:
            raise ConfigError("must be at least 2", key=key, value=value)
    if not args.rate > 0:
        raise ConfigError("must be positive", key="--rate", value=args.rate)
    print_figures(run(args.images, args.latency_samples, args.rate, args.calls), args.json, width=30)
    return 0
