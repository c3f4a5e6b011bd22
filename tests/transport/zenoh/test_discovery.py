"""A graph view from tokens: node, topic and service lists."""

from armsight.transport.zenoh.discovery import GraphView
from armsight.transport.zenoh.liveliness import EndpointInfo, EntityKind, NodeInfo
from armsight.transport.zenoh.qos import IMAGE_QOS, RELIABLE_QOS, SERVICE_QOS

H = "RIHS01_" + "ab" * 32
A, B = "a1", "b2"


def _tokens():
    cam = NodeInfo(0, A, 0, "depth_cam")
    app = NodeInfo(0, B, 0, "color_sorting", namespace="/lab")
    return [
        cam.token_key(),
        EndpointInfo(cam, 1, EntityKind.PUBLISHER, "/depth_cam/rgb/image_raw", "sensor_msgs/msg/Image", H,
                     IMAGE_QOS).token_key(),
        EndpointInfo(cam, 2, EntityKind.SERVICE, "/depth_cam/init_finish", "std_srvs/srv/Trigger", H,
                     SERVICE_QOS).token_key(),
        app.token_key(),
        EndpointInfo(app, 1, EntityKind.SUBSCRIPTION, "/depth_cam/rgb/image_raw", "sensor_msgs/msg/Image", H,
                     IMAGE_QOS).token_key(),
        EndpointInfo(app, 2, EntityKind.PUBLISHER, "/servo_controller", "servo_controller_msgs/msg/ServosPosition",
                     H, RELIABLE_QOS).token_key(),
        EndpointInfo(app, 3, EntityKind.CLIENT, "/depth_cam/init_finish", "std_srvs/srv/Trigger", H,
                     SERVICE_QOS).token_key(),
        "@ros2_lv/0/zz/not/a/token",
    ]


def test_lists():
    view = GraphView.from_keys(_tokens())
    assert view.node_names() == ["/depth_cam", "/lab/color_sorting"]
    assert view.topic_names_and_types() == {
        "/depth_cam/rgb/image_raw": ["sensor_msgs/msg/Image"],
        "/servo_controller": ["servo_controller_msgs/msg/ServosPosition"],
    }
    assert view.service_names_and_types() == {"/depth_cam/init_finish": ["std_srvs/srv/Trigger"]}
    assert view.ignored == 1
    pubs = view.endpoints_of("/depth_cam/rgb/image_raw", EntityKind.PUBLISHER)
    subs = view.endpoints_of("/depth_cam/rgb/image_raw", EntityKind.SUBSCRIPTION)
    assert [p.node.name for p in pubs] == ["depth_cam"] and [s.node.name for s in subs] == ["color_sorting"]


def test_tokens_going_away_leave_the_view():
    keys = _tokens()
    view = GraphView.from_keys(keys)
    for key in keys[3:7]:  # the app's session closed
        view.apply(key, alive=False)
    assert view.node_names() == ["/depth_cam"]
    assert list(view.topic_names_and_types()) == ["/depth_cam/rgb/image_raw"]
    assert view.endpoints_of("/depth_cam/rgb/image_raw", EntityKind.SUBSCRIPTION) == []
