"""A small rmw_zenoh peer for the CLI tests, run as its own process: ``python ros2_peer.py ENDPOINT``.

Node ``/talker`` publishes ``/chatter`` (std_msgs/msg/String, ``hello N``) and ``/camera/image_raw``
(a 640x480 bgr8 Image, best effort keep last 1) every 50 ms, subscribes to ``/commands`` (std_msgs/msg/String),
and serves ``/talker/enable`` (std_srvs/srv/SetBool: replies success and says what it was set to). Each command
it receives is printed on stdout as ``command: TEXT``; ``ready`` once everything is declared. Stops on SIGTERM
or when stdin closes.
"""

from __future__ import annotations

import sys
import threading

import numpy as np

from armsight.transport.zenoh.config import SessionSettings
from armsight.transport.zenoh.qos import IMAGE_QOS
from armsight.transport.zenoh.session import ZenohSession
from armsight.wire import deserialize, serialize, type_hash
from armsight.wire.image import image_from_array
from armsight.wire.msgs.std_msgs import String
from armsight.wire.msgs.std_srvs import SetBool

PERIOD_S = 0.05


def main(endpoint: str) -> None:
    stop = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
    settings = SessionSettings.from_flags(connect=[endpoint], listen=["tcp/127.0.0.1:0"])
    with ZenohSession(settings) as session:
        node = session.create_node("talker")
        chatter = node.create_publisher("/chatter", "std_msgs/msg/String", type_hash("std_msgs/msg/String"))
        camera = node.create_publisher("/camera/image_raw", "sensor_msgs/msg/Image",
                                       type_hash("sensor_msgs/msg/Image"), IMAGE_QOS)
        wake = threading.Event()
        commands = node.create_subscription("/commands", "std_msgs/msg/String", type_hash("std_msgs/msg/String"),
                                            listener=wake.set)
        enable = node.create_service("/talker/enable", "std_srvs/srv/SetBool", type_hash("std_srvs/srv/SetBool"),
                                     listener=wake.set)
        frame = np.zeros((480, 640, 3), np.uint8)
        image = serialize(image_from_array(frame, "bgr8", 1.5, "camera_frame"))
        print("ready", flush=True)
        n = 0
        while not stop.is_set():
            chatter.publish(serialize(String(f"hello {n}")))
            camera.publish(image)
            n += 1
            while (cmd := commands.take()) is not None:
                print(f"command: {deserialize(cmd.payload, 'std_msgs/msg/String').data}", flush=True)
            while (request := enable.take_request()) is not None:
                data = deserialize(request.payload, "std_srvs/srv/SetBool_Request").data
                request.respond(serialize(SetBool.Response(True, f"enabled is {str(data).lower()}")))
            wake.wait(PERIOD_S)
            wake.clear()


if __name__ == "__main__":
    main(sys.argv[1])
