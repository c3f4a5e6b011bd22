"""ROS 2 CDR speed: armsight bench wire [--json].

Median time of one serialization and one deserialization of the messages armsight publishes most: a
640x480 bgr8 camera frame (``image_*``, milliseconds; the goal for serializing one is <= 0.2 ms), its
CameraInfo, the servo read-back (ServoStateList, 6 servos), the joint states and the detections of a
sorting scene (ObjectsInfo, 9 objects) (``*_us_median``, microseconds). ``image_copy_ms_median`` is the
floor: one copy of the frame's bytes. ``image_deserialize_to_array_ms_median`` includes getting the HxWx3
view. With the rosbags library installed (a test extra) the same image through its CDR serializer, for
comparison (``rosbags_*``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from armsight.figures import print_figures
from armsight.wire import deserialize, serialize
from armsight.wire.image import image_array, image_from_array
from armsight.wire.msgs.armsight_msgs import ObjectInfo, ObjectsInfo
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.msgs.sensor_msgs import CameraInfo, JointState
from armsight.wire.msgs.servo_controller_msgs import ServoState, ServoStateList
from armsight.wire.msgs.std_msgs import Header


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeat", type=int, default=500, help="timed runs of each operation (default 500)")
    parser.add_argument("--seed", type=int, default=0)


def median_ns(fn: Callable[[], Any], repeat: int) -> float:
    """Median wall time of ``fn()`` in nanoseconds, after a warm-up (the first call compiles the codec)."""
    for _ in range(max(3, repeat // 20)):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter_ns()
        fn()
        times.append(time.perf_counter_ns() - t0)
    return float(statistics.median(times))


def sample_messages(seed: int = 0) -> dict[str, Any]:
    rng = np.random.default_rng(seed)
    stamp = Time(1_765_700_000, 123_456_789)
    frame = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    k = np.array([600.0, 0.0, 320.0, 0.0, 600.0, 240.0, 0.0, 0.0, 1.0])
    p = np.c_[k.reshape(3, 3), np.zeros(3)].reshape(-1)
    return {
        "image": image_from_array(frame, "bgr8", stamp, "depth_cam_rgb_frame"),
        "camera_info": CameraInfo(Header(stamp, "depth_cam_rgb_frame"), 480, 640, "plumb_bob",
                                  rng.normal(0, 0.01, 5), k, np.eye(3).reshape(-1), p),
        "servo_states": ServoStateList(Header(stamp), [ServoState(i, 500, 500 + i, -i, 7400) for i in range(1, 7)]),
        "joint_states": JointState(Header(stamp), [f"joint{i}" for i in range(1, 6)] + ["r_joint"],
                                   rng.uniform(-1, 1, 6), np.zeros(6), np.zeros(6)),
        "objects": ObjectsInfo(Header(stamp, "depth_cam_rgb_frame"), [
            ObjectInfo(("red", "green", "blue")[i % 3], "color", 100.0 + 40 * i, 200.0, 38.0, 38.0, 12.0,
                       rng.uniform(0, 640, 8), True, np.array([0.1, 0.01 * i, 0.015]), True, 12.0, i, 1.0)
            for i in range(9)
        ]),
    }


def run(repeat: int = 500, seed: int = 0, with_rosbags: bool = True) -> dict[str, Any]:
    msgs = sample_messages(seed)
    image = msgs["image"]
    payload = serialize(image)
    name = image.TYPE_NAME
    frame = image.data
    out: dict[str, Any] = {
        "image_bytes": len(payload),
        "image_serialize_ms_median": median_ns(lambda: serialize(image), repeat) / 1e6,
        "image_deserialize_ms_median": median_ns(lambda: deserialize(payload, name), repeat) / 1e6,
        "image_deserialize_to_array_ms_median":
            median_ns(lambda: image_array(deserialize(payload, name)), repeat) / 1e6,
        "image_copy_ms_median": median_ns(lambda: bytearray(frame.data), repeat) / 1e6,
    }
    for key in ("camera_info", "servo_states", "joint_states", "objects"):
        msg = msgs[key]
        data = serialize(msg)
        out[f"{key}_bytes"] = len(data)
        out[f"{key}_serialize_us_median"] = median_ns(lambda m=msg: serialize(m), repeat) / 1e3
        out[f"{key}_deserialize_us_median"] = median_ns(lambda d=data, m=msg: deserialize(d, type(m)), repeat) / 1e3
    if with_rosbags:
        out.update(_rosbags_figures(image, payload, repeat))
    for k, v in out.items():
        if isinstance(v, float):
            out[k] = round(v, 4)
    return out


def _rosbags_figures(image: Any, payload: bytearray, repeat: int) -> dict[str, Any]:
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:  # a test extra; without it, no comparison
        return {}
    store = get_typestore(Stores.ROS2_JAZZY)
    types = store.types
    h = types["std_msgs/msg/Header"](types["builtin_interfaces/msg/Time"](image.header.stamp.sec,
                                                                           image.header.stamp.nanosec),
                                     image.header.frame_id)
    theirs = types[image.TYPE_NAME](h, image.height, image.width, image.encoding, image.is_bigendian,
                                    image.step, np.asarray(image.data).reshape(-1))
    frozen = bytes(payload)
    return {
        "rosbags_image_serialize_ms_median":
            median_ns(lambda: store.serialize_cdr(theirs, image.TYPE_NAME), repeat) / 1e6,
        "rosbags_image_deserialize_ms_median":
            median_ns(lambda: store.deserialize_cdr(frozen, image.TYPE_NAME), repeat) / 1e6,
    }


def main(args: argparse.Namespace) -> int:
    print_figures(run(repeat=args.repeat, seed=args.seed), args.json, width=40)
    return 0
