"""Live: a router on 127.0.0.1 (a free port), two sessions through it, the rmw_zenoh wire format on real traffic.

Nothing leaves loopback: multicast scouting is off, every endpoint is 127.0.0.1, and the test checks every
open link. Conditions are waited for with generous timeouts (a loaded 2-core machine); nothing is timed.
"""

import threading
import time

import pytest

from armsight.transport.zenoh.attachment import Attachment
from armsight.transport.zenoh.config import SessionSettings
from armsight.transport.zenoh.liveliness import EndpointInfo, EntityKind, NodeInfo, parse_token
from armsight.transport.zenoh.qos import IMAGE_QOS, RELIABLE_QOS, Durability, QoSProfile
from armsight.transport.zenoh.router import ZenohRouter
from armsight.transport.zenoh.session import (
    SHM_MIN_BYTES,
    SHM_POOL_BYTES,
    ServiceError,
    ZenohSession,
    _SharedMemory,
)

STRING_HASH = "RIHS01_" + "1f" * 32
IMAGE_HASH = "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47"
TRIGGER_HASH = "RIHS01_eeff2cd6fa5ad9d27cdf4dec64818317839b62f212a91e6b5304b634b2062c5f"
EMPTY_REQUEST = bytes.fromhex("0001000000")  # CDR header and Trigger's one dummy byte
WAIT_S = 30.0


def wait_for(condition, timeout: float = WAIT_S, what: str = "condition") -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(0.01)


@pytest.fixture(scope="module")
def router():
    with ZenohRouter(["tcp/127.0.0.1:0"]) as r:
        yield r


@pytest.fixture(scope="module")
def sessions(router):
    (locator,) = router.locators()
    assert locator.startswith("tcp/127.0.0.1:") and not locator.endswith(":0")
    settings = SessionSettings.from_flags(connect=[locator], listen=["tcp/127.0.0.1:0"])
    assert settings.loopback_only
    a, b = ZenohSession(settings, domain_id=0), ZenohSession(settings, domain_id=0)
    try:
        wait_for(lambda: router.zid in a.routers() and router.zid in b.routers(), what="both sessions on the router")
        yield a, b
    finally:
        a.close()
        b.close()


def test_every_link_is_loopback(sessions):
    for s in sessions:
        links = s.links()
        assert links, "a session with no link tested nothing"
        for src, dst in links:
            assert src.startswith("tcp/127.0.0.1:") and dst.startswith("tcp/127.0.0.1:"), (src, dst)


def test_publish_subscribe_with_the_attachment(sessions):
    a, b = sessions
    talker, listener = a.create_node("talker"), b.create_node("listener")
    try:
        sub = listener.create_subscription("/chatter", "std_msgs/msg/String", STRING_HASH, RELIABLE_QOS)
        pub = talker.create_publisher("/chatter", "std_msgs/msg/String", STRING_HASH, RELIABLE_QOS)
        assert pub.key_expr == sub.key_expr == f"0/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
        wait_for(pub.has_subscribers, what="the subscription to match")
        payloads = [bytes.fromhex("00010000") + (i + 1).to_bytes(4, "little") + b"x" * i + b"\0" for i in range(5)]
        sent = [pub.publish(p) for p in payloads]
        assert [s.sequence_number for s in sent] == [0, 1, 2, 3, 4]
        wait_for(lambda: sub.stats().received == 5, what="five samples")
        got = [sub.take() for _ in range(5)]
        assert sub.take() is None
        assert [m.payload for m in got] == payloads
        assert [m.attachment for m in got] == sent  # sequence number, source timestamp and GID as sent
        assert {m.attachment.gid for m in got} == {pub.gid} and len(pub.gid) == 16
        assert sub.stats().rejected == 0
    finally:
        talker.close()
        listener.close()


def test_samples_without_the_attachment_are_dropped(sessions):
    a, b = sessions
    node = b.create_node("strict")
    try:
        sub = node.create_subscription("/bare", "std_msgs/msg/String", STRING_HASH)
        raw = a._z.declare_publisher(sub.key_expr)  # a non-rmw_zenoh writer
        wait_for(lambda: raw.matching_status.matching, what="the subscription to match")
        raw.put(b"\x00\x01\x00\x00\x01\x00\x00\x00\x00")
        raw.put(b"\x00\x01\x00\x00\x01\x00\x00\x00\x00", attachment=b"short")
        wait_for(lambda: sub.stats().rejected == 2, what="two rejected samples")
        assert sub.take() is None and sub.stats().received == 0
        raw.undeclare()
    finally:
        node.close()


def test_images_keep_only_the_latest_frame(sessions):
    a, b = sessions
    camera, viewer = a.create_node("depth_cam"), b.create_node("viewer")
    try:
        sub = viewer.create_subscription("/depth_cam/rgb/image_raw", "sensor_msgs/msg/Image", IMAGE_HASH, IMAGE_QOS)
        pub = camera.create_publisher("/depth_cam/rgb/image_raw", "sensor_msgs/msg/Image", IMAGE_HASH, IMAGE_QOS)
        wait_for(pub.has_subscribers, what="the image subscription to match")
        # A viewer that never takes: frames arrive one after another, and each one replaces the last.
        frame_size = 921_664  # a 640x480 bgr8 Image's CDR size
        last = None
        for i in range(200):
            before = sub.stats().received
            last = pub.publish(i.to_bytes(4, "little") * (frame_size // 4))
            deadline = time.monotonic() + 5.0  # best effort may drop a frame: then send the next one
            while sub.stats().received == before and time.monotonic() < deadline:
                time.sleep(0.005)
            if sub.stats().received >= 6:
                break
        stats = sub.stats()
        assert stats.received >= 6, stats
        assert stats.pending == 1 and stats.dropped == stats.received - 1  # the queue never grew
        newest = sub.take()
        assert newest.attachment.sequence_number == last.sequence_number
        assert newest.payload[:4] == last.sequence_number.to_bytes(4, "little") and len(newest.payload) == frame_size
        assert sub.take() is None
    finally:
        camera.close()
        viewer.close()


def test_service_reply_carries_the_request_number_and_client_gid(sessions):
    a, b = sessions
    manager, app = b.create_node("controller_manager"), a.create_node("color_sorting")
    try:
        requests = []
        arrived = threading.Event()
        server = manager.create_service("/controller_manager/init_finish", "std_srvs/srv/Trigger", TRIGGER_HASH,
                                        listener=arrived.set)
        client = app.create_client("/controller_manager/init_finish", "std_srvs/srv/Trigger", TRIGGER_HASH,
                                   timeout=WAIT_S)
        assert client.key_expr == server.key_expr == (
            "0/controller_manager/init_finish/std_srvs::srv::dds_::Trigger_/" + TRIGGER_HASH)
        wait_for(client.service_is_ready, what="the server to match")

        response = bytes.fromhex("00010000") + b"\x01\0\0\0" + (3).to_bytes(4, "little") + b"ok\0"

        def serve():  # answers from another thread, later: the server side is asynchronous
            for _ in range(2):
                assert arrived.wait(WAIT_S)
                arrived.clear()
                request = server.take_request()
                requests.append(request)
                request.respond(response)

        worker = threading.Thread(target=serve)
        worker.start()
        replies = []
        for _ in range(2):
            replies.append(client.call_async(EMPTY_REQUEST).result(timeout=WAIT_S))
        worker.join(WAIT_S)

        assert [r.payload for r in requests] == [EMPTY_REQUEST] * 2
        assert [r.attachment.sequence_number for r in requests] == [1, 2]  # a client numbers from 1
        assert {r.attachment.gid for r in requests} == {client.gid}
        for request, reply in zip(requests, replies, strict=True):
            assert reply.payload == response
            assert reply.attachment.sequence_number == request.attachment.sequence_number
            assert reply.attachment.gid == client.gid
        assert len(Attachment.decode(replies[0].attachment.encode()).encode()) == 33
    finally:
        manager.close()
        app.close()


def test_a_call_without_a_server_fails_instead_of_hanging(sessions):
    a, _ = sessions
    node = a.create_node("lonely")
    try:
        client = node.create_client("/nobody/home", "std_srvs/srv/Trigger", TRIGGER_HASH, timeout=2.0)
        assert not client.service_is_ready()
        with pytest.raises(ServiceError, match="/nobody/home"):
            client.call_async(EMPTY_REQUEST).result(timeout=WAIT_S)
    finally:
        node.close()


def test_liveliness_tokens_seen_by_a_watcher_and_a_get(sessions):
    a, b = sessions
    events = []
    watcher = a.watch_graph(lambda info, alive: events.append((info, alive)))
    cam = b.create_node("depth_cam", namespace="/")
    try:
        pub = cam.create_publisher("/depth_cam/rgb/image_raw", "sensor_msgs/msg/Image", IMAGE_HASH, IMAGE_QOS)
        srv = cam.create_service("/depth_cam/init_finish", "std_srvs/srv/Trigger", TRIGGER_HASH)
        expected_node = NodeInfo(0, b.zid, cam.info.node_id, "depth_cam")
        assert cam.info.token_key() == (
            f"@ros2_lv/0/{b.zid}/{cam.info.node_id}/{cam.info.node_id}/NN/%/%/depth_cam")
        assert pub.info.token_key() == (
            f"@ros2_lv/0/{b.zid}/{cam.info.node_id}/{pub.info.entity_id}/MP/%/%/depth_cam/"
            f"%depth_cam%rgb%image_raw/sensor_msgs::msg::dds_::Image_/{IMAGE_HASH}/2::,1:,:,:,,")

        def seen():
            view = watcher.snapshot()
            return (cam.info.token_key() in view.nodes and pub.info.token_key() in view.endpoints
                    and srv.info.token_key() in view.endpoints)

        wait_for(seen, what="the watcher to see the camera's tokens")
        view = watcher.snapshot()
        assert view.nodes[cam.info.token_key()] == expected_node
        assert view.endpoints[pub.info.token_key()] == EndpointInfo(
            expected_node, pub.info.entity_id, EntityKind.PUBLISHER, "/depth_cam/rgb/image_raw",
            "sensor_msgs/msg/Image", IMAGE_HASH, IMAGE_QOS)
        assert "/depth_cam" in view.node_names()
        assert view.topic_names_and_types()["/depth_cam/rgb/image_raw"] == ["sensor_msgs/msg/Image"]
        assert view.service_names_and_types()["/depth_cam/init_finish"] == ["std_srvs/srv/Trigger"]
        # A one-shot get (what ``node list`` does) sees them too.
        wait_for(lambda: pub.info.token_key() in a.graph(timeout=5.0).endpoints, what="a liveliness get")
        assert parse_token(srv.info.token_key()).kind == EntityKind.SERVICE
        # Entities are distinct within the session and their GIDs differ.
        assert len({cam.info.node_id, pub.info.entity_id, srv.info.entity_id}) == 3
        assert pub.gid != srv.gid
    finally:
        cam.close()
    wait_for(lambda: not any(k.startswith(f"@ros2_lv/0/{b.zid}/{cam.info.node_id}/")
                             for k in (*watcher.snapshot().nodes, *watcher.snapshot().endpoints)),
             what="the closed node's tokens to go")
    assert (expected_node, False) in events
    watcher.close()


def test_transient_local_late_joiner_gets_the_kept_samples(sessions):
    a, b = sessions
    controller, app = a.create_node("servo_controller"), b.create_node("late_app")
    latched = QoSProfile(durability=Durability.TRANSIENT_LOCAL, depth=2)
    try:
        pub = controller.create_publisher("/controller_manager/servo_states", "std_msgs/msg/String", STRING_HASH,
                                          latched)
        sent = [pub.publish(bytes([0, 1, 0, 0, i])) for i in range(3)]  # before anyone listens
        sub = app.create_subscription("/controller_manager/servo_states", "std_msgs/msg/String", STRING_HASH,
                                      latched)
        wait_for(lambda: sub.stats().received >= 2, what="the kept samples")
        got = [sub.take(), sub.take()]
        assert [m.attachment for m in got] == sent[1:]  # the last two, attachments as published
        assert [m.payload for m in got] == [bytes([0, 1, 0, 0, 1]), bytes([0, 1, 0, 0, 2])]
        token = parse_token(pub.info.token_key())
        assert token.qos.durability == Durability.TRANSIENT_LOCAL and pub.info.token_key().endswith("/:1:,2:,:,:,,")
    finally:
        controller.close()
        app.close()


@pytest.mark.parametrize("pool_bytes", [SHM_POOL_BYTES, SHM_MIN_BYTES], ids=["shared-memory", "pool-too-small"])
def test_large_payloads_arrive_whole_through_shared_memory_or_past_it(sessions, monkeypatch, pool_bytes):
    a, b = sessions
    monkeypatch.setattr(a, "_shared_memory", _SharedMemory(pool_bytes))
    talker, listener = a.create_node("big_talker"), b.create_node("big_listener")
    try:
        sub = listener.create_subscription("/big", "sensor_msgs/msg/Image", IMAGE_HASH, QoSProfile(depth=100))
        pub = talker.create_publisher("/big", "sensor_msgs/msg/Image", IMAGE_HASH, RELIABLE_QOS)
        wait_for(pub.has_subscribers, what="the subscription to match")
        payloads = [bytearray([i]) * 300_000 + bytes(range(256)) for i in range(30)]  # 30 x 300 kB > 17 chunks' worth
        sent = [pub.publish(p) for p in payloads]
        wait_for(lambda: sub.stats().received == len(payloads), what="every large sample")
        got = [sub.take() for _ in payloads]
        assert [m.payload for m in got] == [bytes(p) for p in payloads]
        assert [m.attachment for m in got] == sent
        memory = a._shared_memory
        if pool_bytes == SHM_POOL_BYTES:
            assert memory.shared == len(payloads) and memory.copied == 0
        else:  # not one 300 kB chunk fits: every sample took the plain copy, none was lost
            assert memory.shared == 0 and memory.copied == len(payloads)
    finally:
        talker.close()
        listener.close()
