"""Liveliness token keys against those read off a live rmw_zenoh session, and parsing them back."""

import pytest

from armsight.transport.zenoh.errors import WireFormatError
from armsight.transport.zenoh.liveliness import (
    EndpointInfo,
    EntityKind,
    NodeInfo,
    liveliness_selector,
    parse_token,
)
from armsight.transport.zenoh.qos import IMAGE_QOS, SERVICE_QOS, QoSProfile

ZID = "abb14af08c7f5036a4ee24b313921ec9"
IMAGE_HASH = "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47"
TRIGGER_HASH = "RIHS01_eeff2cd6fa5ad9d27cdf4dec64818317839b62f212a91e6b5304b634b2062c5f"
SEEN_NODE = "@ros2_lv/0/abb14af08c7f5036a4ee24b313921ec9/0/0/NN/%/%/depth_cam"
SEEN_PUBLISHER = ("@ros2_lv/0/abb14af08c7f5036a4ee24b313921ec9/0/0/MP/%/%/depth_cam/%depth_cam%rgb%image_raw/"
                  "sensor_msgs::msg::dds_::Image_/"
                  "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47/::,10:,:,:,,")

CAMERA = NodeInfo(domain_id=0, zid=ZID, node_id=0, name="depth_cam")


def test_node_token_matches_rmw_zenoh():
    assert CAMERA.token_key() == SEEN_NODE


def test_publisher_token_matches_rmw_zenoh():
    pub = EndpointInfo(CAMERA, 0, EntityKind.PUBLISHER, "/depth_cam/rgb/image_raw", "sensor_msgs/msg/Image",
                       IMAGE_HASH, QoSProfile())
    assert pub.token_key() == SEEN_PUBLISHER


def test_seen_tokens_parse_back():
    node = parse_token(SEEN_NODE)
    assert node == CAMERA and node.fully_qualified_name == "/depth_cam"
    pub = parse_token(SEEN_PUBLISHER)
    assert isinstance(pub, EndpointInfo)
    assert (pub.kind, pub.name, pub.ros_type, pub.type_hash) == (
        EntityKind.PUBLISHER, "/depth_cam/rgb/image_raw", "sensor_msgs/msg/Image", IMAGE_HASH)
    assert pub.qos == QoSProfile() and pub.node == CAMERA


def test_service_server_and_client_tokens():
    manager = NodeInfo(0, ZID, 3, "controller_manager")
    server = EndpointInfo(manager, 4, EntityKind.SERVICE, "/controller_manager/init_finish", "std_srvs/srv/Trigger",
                          TRIGGER_HASH, SERVICE_QOS)
    assert server.token_key() == (
        f"@ros2_lv/0/{ZID}/3/4/SS/%/%/controller_manager/%controller_manager%init_finish/"
        f"std_srvs::srv::dds_::Trigger_/{TRIGGER_HASH}/::,10:,:,:,,")
    app = NodeInfo(0, ZID, 7, "color_sorting", namespace="/arm", enclave="/secure")
    client = EndpointInfo(app, 9, EntityKind.CLIENT, "/controller_manager/init_finish", "std_srvs/srv/Trigger",
                          "TypeHashNotSupported", SERVICE_QOS)
    key = client.token_key()
    assert key.startswith(f"@ros2_lv/0/{ZID}/7/9/SC/%secure/%arm/color_sorting/%controller_manager%init_finish/")
    assert parse_token(key) == client
    assert parse_token(server.token_key()) == server


def test_namespaced_node_and_image_subscription_round_trip():
    node = NodeInfo(12, ZID, 5, "viewer", namespace="/lab/arm1")
    assert node.token_key() == f"@ros2_lv/12/{ZID}/5/5/NN/%/%lab%arm1/viewer"
    assert node.fully_qualified_name == "/lab/arm1/viewer"
    sub = EndpointInfo(node, 6, EntityKind.SUBSCRIPTION, "/depth_cam/rgb/image_raw", "sensor_msgs/msg/Image",
                       IMAGE_HASH, IMAGE_QOS)
    assert sub.token_key().endswith(f"/{IMAGE_HASH}/2::,1:,:,:,,")
    assert parse_token(sub.token_key()) == sub
    assert parse_token(node.token_key()) == node


def test_selector_covers_one_domain():
    assert liveliness_selector(0) == "@ros2_lv/0/**"
    assert SEEN_NODE.startswith(liveliness_selector(0)[:-2])


@pytest.mark.parametrize("bad", [
    "0/depth_cam/rgb/image_raw",
    "@ros2_lv/0/abb1/0/0/NN/%/%",
    "@ros2_lv/0/abb1/0/0/XX/%/%/depth_cam",
    "@ros2_lv/x/abb1/0/0/NN/%/%/depth_cam",
    "@ros2_lv/0/NOTHEX/0/0/NN/%/%/depth_cam",
    "@ros2_lv/0/abb1/0/0/NN/%/%/depth_cam/extra",
    "@ros2_lv/0/abb1/0/0/NN/%/no_slash/depth_cam",
    SEEN_PUBLISHER.replace("sensor_msgs::msg::dds_::Image_", "Image"),
    SEEN_PUBLISHER.replace("::,10:,:,:,,", "::10"),
    SEEN_PUBLISHER.replace("/MP/", "/NN/"),
])
def test_foreign_keys_are_wire_errors(bad):
    with pytest.raises(WireFormatError):
        parse_token(bad)
