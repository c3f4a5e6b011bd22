"""What an armsight graph puts on the wire, read with the Zenoh binding alone, as an rmw_zenoh_cpp peer reads it
(issue 12; rmw_zenoh's docs/design.md, ../shared/ros2-wire.md): for a topic (the camera's image, best effort keep
last 1; the servo commands reliable) and a service (a Trigger ``init_finish``) the key expressions, the CDR
payload and its encoding, the 33-byte attachment on samples, queries and replies, and the liveliness tokens, in
``ROS_DOMAIN_ID`` 7 and in Humble's form. None of armsight's own decoders reads what is checked here: the
expectations are written out from the documented layout. A router on 127.0.0.1 (a free port); conditions are
waited for, nothing is timed.
"""

from __future__ import annotations

import struct
import threading
import time

import numpy as np
import pytest
import zenoh

from armsight.bringup.transport_options import TransportOptions, open_transport
from armsight.graph import Graph, qos_profile_latest_image
from armsight.graph.executor import ManualClock
from armsight.transport.zenoh.config import SessionSettings, open_zenoh
from armsight.transport.zenoh.router import ZenohRouter
from armsight.wire.image import image_from_array
from armsight.wire.msgs import std_srvs
from armsight.wire.msgs.sensor_msgs import Image
from armsight.wire.msgs.servo_controller_msgs import ServosPosition

WAIT_S = 60.0
DOMAIN = 7
IMAGE_HASH = "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47"
TRIGGER_HASH = "RIHS01_eeff2cd6fa5ad9d27cdf4dec64818317839b62f212a91e6b5304b634b2062c5f"
HASHES = {"jazzy": (IMAGE_HASH, TRIGGER_HASH), "humble": ("TypeHashNotSupported",) * 2}


@pytest.fixture(scope="module")
def locator():
    with ZenohRouter(["tcp/127.0.0.1:0"]) as router:
        (loc,) = router.locators()
        yield loc


def attachment(raw: bytes) -> tuple[int, int, bytes]:
    """(sequence number, source timestamp ns, GID) from the documented 33 bytes."""
    assert len(raw) == 33 and raw[16] == 0x10, raw.hex()
    seq, stamp = struct.unpack_from("<Qq", raw)
    return seq, stamp, raw[17:]


def wait(condition, what: str, graph: Graph | None = None) -> None:
    deadline = time.monotonic() + WAIT_S
    while not condition():
        if graph is not None:
            graph.spin_once()
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


@pytest.mark.parametrize("distro", ["jazzy", "humble"])
def test_a_topic_and_a_service_as_rmw_zenoh_lays_them_out(locator, monkeypatch, distro):
    image_hash, trigger_hash = HASHES[distro]
    monkeypatch.setenv("ROS_DOMAIN_ID", str(DOMAIN))
    settings = SessionSettings.from_flags(connect=[locator], listen=["tcp/127.0.0.1:0"])
    transport = open_transport(TransportOptions("zenoh", settings, distro))
    graph = Graph(ManualClock(), transport=transport)
    peer = open_zenoh(settings)  # the other side: plain Zenoh, no armsight session
    samples: list[zenoh.Sample] = []
    lock = threading.Lock()

    def keep(sample: zenoh.Sample) -> None:
        with lock:
            samples.append(sample)

    image_key = f"{DOMAIN}/depth_cam/rgb/image_raw/sensor_msgs::msg::dds_::Image_/{image_hash}"
    service_key = f"{DOMAIN}/controller_manager/init_finish/std_srvs::srv::dds_::Trigger_/{trigger_hash}"
    sub = peer.declare_subscriber(f"{DOMAIN}/depth_cam/rgb/image_raw/**", keep)
    try:
        camera = graph.create_node("depth_cam")
        pub = camera.create_publisher(Image, "/depth_cam/rgb/image_raw", qos_profile_latest_image)
        calls = []

        def init_finish(req, resp):
            calls.append(req)
            resp.success, resp.message = True, "ready"
            return resp

        graph.create_node("controller_manager").create_service(std_srvs.Trigger, "~/init_finish", init_finish)
        # an app's servo commands: the graph's default QoS
        graph.create_node("color_sorting").create_publisher(ServosPosition, "/servo_controller")

        # Liveliness: the node, publisher and service server tokens, in the documented layout.
        zid = str(transport.session.zid)

        alive: set[str] = set()

        def on_token(sample: zenoh.Sample) -> None:
            with lock:
                (alive.add if sample.kind == zenoh.SampleKind.PUT else alive.discard)(str(sample.key_expr))

        watch = peer.liveliness().declare_subscriber(f"@ros2_lv/{DOMAIN}/{zid}/**", on_token, history=True)

        def tokens() -> list[str]:
            with lock:
                return sorted(alive)

        wait(lambda: sum(("/MP/" in k) + ("/SS/" in k) + ("/NN/" in k) for k in tokens()) >= 6, "the tokens")
        watch.undeclare()
        seen = tokens()
        commands = [k for k in seen if "/MP/" in k and "servo_controller" in k]
        mp = [k for k in seen if "/MP/" in k and k not in commands]
        ss = [k for k in seen if "/SS/" in k]
        nn = [k for k in seen if "/NN/" in k]
        assert len(mp) == 1 and len(ss) == 1 and len(nn) == 3 and len(commands) == 1, seen
        # @ros2_lv/<domain>/<zid>/<node id>/<entity id>/MP/<enclave %>/<namespace %>/<node>/<mangled topic>/
        # <dds type>/<hash>/<qos: best effort (2), volatile, keep last 1>
        assert mp[0].startswith(f"@ros2_lv/{DOMAIN}/{zid}/")
        assert mp[0].split("/", 5)[5] == (f"MP/%/%/depth_cam/%depth_cam%rgb%image_raw/sensor_msgs::msg::dds_::Image_/"
                                          f"{image_hash}/2::,1:,:,:,,")
        # reliable, volatile, keep last 10: the defaults left empty
        assert ss[0].split("/", 5)[5] == (f"SS/%/%/controller_manager/%controller_manager%init_finish/"
                                          f"std_srvs::srv::dds_::Trigger_/{trigger_hash}/::,10:,:,:,,")
        # commands: reliable, volatile, keep last 10 (the type's hash is computed like the others')
        assert commands[0].split("/", 5)[5].startswith(
            "MP/%/%/color_sorting/%servo_controller/servo_controller_msgs::msg::dds_::ServosPosition_/")
        assert commands[0].endswith("/::,10:,:,:,,")
        node_ids = {k.split("/")[3] for k in nn}
        assert {k.split("/")[3] for k in (*mp, *ss, *commands)} <= node_ids
        assert all(k.split("/")[3] == k.split("/")[4] for k in nn)  # a node's token: its id twice
        assert {k.rsplit("/", 1)[1] for k in nn} == {"depth_cam", "controller_manager", "color_sorting"}

        # The topic: key, CDR encoding and payload, the attachment numbering samples from 0 with one GID.
        wait(lambda: pub.get_subscription_count() > 0, "the plain subscriber to match", graph)
        frame = np.arange(480 * 640 * 3, dtype=np.uint32).astype(np.uint8).reshape(480, 640, 3)
        for i in range(3):
            pub.publish(image_from_array(frame, "bgr8", 1.5 + i, "depth_cam_rgb_frame"))
            wait(lambda i=i: len(samples) > i, f"sample {i}", graph)
        with lock:
            got = list(samples)
        assert [str(s.key_expr) for s in got] == [image_key] * 3
        assert all(str(s.encoding).startswith("application/cdr") for s in got)
        body = got[0].payload.to_bytes()
        assert len(body) == 921_664
        head = (bytes.fromhex("00010000") + struct.pack("<iI", 1, 500_000_000) + struct.pack("<I", 20)
                + b"depth_cam_rgb_frame\0")
        assert body.startswith(head)
        assert body[len(head):len(head) + 8] == struct.pack("<II", 480, 640)
        assert body.endswith(frame.tobytes())
        marks = [attachment(s.attachment.to_bytes()) for s in got]
        assert [m[0] for m in marks] == [0, 1, 2]
        assert len({m[2] for m in marks}) == 1
        assert 2020 < 1970 + marks[0][1] / 1e9 / 86400 / 365.25 < 2100  # ns since the epoch

        # The service: a query with the client's attachment (its sequence number, its GID) to the service key;
        # the reply carries both back, with the server's own timestamp, and a CDR Trigger response.
        gid = bytes(range(0xA0, 0xB0))
        sent_at = time.time_ns()
        request = struct.pack("<Qq", 5, sent_at) + b"\x10" + gid
        replies: list[zenoh.Reply] = []

        def query() -> None:
            replies.extend(peer.get(service_key, payload=bytes.fromhex("0001000000"), attachment=request,
                                    encoding=zenoh.Encoding("application/cdr"),
                                    target=zenoh.QueryTarget.ALL_COMPLETE,
                                    consolidation=zenoh.ConsolidationMode.NONE, timeout=WAIT_S))

        asking = threading.Thread(target=query)
        asking.start()
        wait(lambda: not asking.is_alive(), "the reply", graph)
        asking.join()
        assert len(calls) == 1
        (reply,) = replies
        assert reply.ok is not None, reply.err.payload.to_string()
        assert str(reply.ok.key_expr) == service_key
        seq, stamp, reply_gid = attachment(reply.ok.attachment.to_bytes())
        assert (seq, reply_gid) == (5, gid) and stamp >= sent_at - 10**9
        message = b"ready\0"
        assert reply.ok.payload.to_bytes() == (bytes.fromhex("00010000") + b"\x01\0\0\0"
                                               + struct.pack("<I", len(message)) + message)
        # A query without the attachment is refused (rmw_zenoh drops what carries none).
        bare = list(peer.get(service_key, payload=bytes.fromhex("0001000000"), timeout=5.0))
        assert bare and all(r.ok is None for r in bare) and len(calls) == 1
    finally:
        sub.undeclare()
        peer.close()
        graph.close()
