"""print a topic's publishing rate, like ``ros2 topic hz`` (average rate, min, max, std dev, window)

Intervals are between arrivals at this process (wall clock), over the last ``--window`` messages; a report
is printed every second once two messages have arrived. ``--json`` prints each report as one JSON object.
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import os
import time
from dataclasses import asdict, dataclass

from armsight.cli._ros2 import add_session_arguments, open_session
from armsight.cli._subscribe import TopicReader, add_topic_arguments
from armsight.errors import ConfigError

DEFAULT_WINDOW = 10000  # as ros2 topic hz
REPORT_PERIOD_S = 1.0


@dataclass(frozen=True)
class RateReport:
    topic: str
    average_rate: float  # Hz: one over the mean interval
    min_s: float
    max_s: float
    std_dev_s: float
    window: int  # intervals measured

    def text(self) -> str:
        return (f"average rate: {self.average_rate:.3f}\n"
                f"\tmin: {self.min_s:.3f}s max: {self.max_s:.3f}s std dev: {self.std_dev_s:.5f}s "
                f"window: {self.window}")


def rate_report(topic: str, arrivals_ns) -> RateReport | None:
    """The rate over consecutive arrival times (ns); None with fewer than two (or no time between them)."""
    times = list(arrivals_ns)
    intervals = [(b - a) / 1e9 for a, b in zip(times, times[1:], strict=False)]
    if not intervals:
        return None
    mean = sum(intervals) / len(intervals)
    if mean <= 0:
        return None
    std = math.sqrt(sum((x - mean) ** 2 for x in intervals) / len(intervals))
    return RateReport(topic, 1.0 / mean, min(intervals), max(intervals), std, len(intervals))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = __doc__.split("\n", 1)[1].strip()
    add_topic_arguments(parser)
    add_session_arguments(parser)
    parser.add_argument("--window", "-w", type=int, default=DEFAULT_WINDOW, metavar="N",
                        help=f"messages the rate is computed over (default {DEFAULT_WINDOW})")
    parser.add_argument("--count", type=int, default=None, metavar="N", help="exit after N reports")
    parser.add_argument("--json", action="store_true", help="each report as one JSON object")
    parser.add_argument("--use-sim-time", action="store_true",
                        help="rates on the /clock the publishers run on (a simulator's), as a ROS 2 node with "
                             "use_sim_time measures them; default: the wall clock")


def main(args: argparse.Namespace) -> int:
    if args.window < 2:
        raise ConfigError("--window must be at least 2", key="--window", value=args.window)
    if args.count is not None and args.count < 1:
        raise ConfigError("--count must be at least 1", key="--count", value=args.count)
    session = open_session(args)
    try:
        # A deep queue: each arrival's time is stamped on receipt, and none may be pushed out unread.
        reader = TopicReader(session, args, f"armsight_topic_hz_{os.getpid()}", depth=1000)
        sim = SimTime(session) if args.use_sim_time else None
        arrivals: collections.deque[int] = collections.deque(maxlen=args.window + 1)
        reports = 0
        next_report = time.monotonic() + REPORT_PERIOD_S
        for received in reader.messages(idle=True):
            if received is not None:
                stamp = received.received_ns if sim is None else sim.at(received.received_ns)
                if stamp is not None:
                    arrivals.append(stamp)
            if time.monotonic() < next_report:
                continue
            next_report = time.monotonic() + REPORT_PERIOD_S
            report = rate_report(reader.topic, arrivals)
            if report is None:
                continue
            print(json.dumps(asdict(report)) if args.json else report.text(), flush=True)
            reports += 1
            if args.count is not None and reports >= args.count:
                break
    finally:
        session.close()
    return 0



class SimTime:
    """``/clock`` as it arrives: the simulated time (ns) that was current at a given wall-clock receipt."""

    def __init__(self, session) -> None:
        import bisect
        import threading

        from armsight.transport.zenoh.qos import IMAGE_QOS
        from armsight.wire import deserialize, type_hash

        self._bisect = bisect
        self._lock = threading.Lock()
        self._wall: collections.deque[int] = collections.deque(maxlen=4000)
        self._sim: collections.deque[int] = collections.deque(maxlen=4000)
        self._deserialize = deserialize
        node = session.create_node(f"armsight_topic_hz_clock_{os.getpid()}")
        name = "rosgraph_msgs/msg/Clock"
        self._sub = node.create_subscription("/clock", name, type_hash(name), IMAGE_QOS, self._on_clock)

    def _on_clock(self) -> None:
        while (got := self._sub.take()) is not None:
            t = self._deserialize(got.payload, "rosgraph_msgs/msg/Clock").clock
            with self._lock:
                self._wall.append(got.received_ns)
                self._sim.append(t.sec * 1_000_000_000 + t.nanosec)

    def at(self, wall_ns: int) -> int | None:
        """The latest /clock received by ``wall_ns``; None before the first."""
        with self._lock:
            i = self._bisect.bisect_right(self._wall, wall_ns)  # deques index in O(n) at worst: small here
            return self._sim[i - 1] if i > 0 else None
