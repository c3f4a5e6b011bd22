from dataclasses import dataclass
from typing import ClassVar

import pytest

from armsight.errors import ConfigError
from armsight.graph import (
    Graph,
    GraphError,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_latest_image,
    type_name,
)
from armsight.graph.messages import Image, JointState, ServoStateList, SetBool, String, Trigger
from armsight.graph.qos import as_qos


@dataclass(frozen=True)
class OtherString:
    """Another class of the same ROS 2 type, as armsight.wire's CDR-capable one will be."""

    TYPE_NAME: ClassVar[str] = "std_msgs/msg/String"
    data: str = ""


@dataclass(frozen=True)
class Unnamed:
    data: str = ""


def test_types_are_known_by_their_ros2_names():
    assert type_name(Image) == "sensor_msgs/msg/Image"
    assert type_name(ServoStateList) == "servo_controller_msgs/msg/ServoStateList"
    assert type_name(JointState) == "sensor_msgs/msg/JointState"
    assert type_name(Trigger) == "std_srvs/srv/Trigger"
    assert type_name(Unnamed) == f"{__name__}.Unnamed"


def test_a_topic_takes_any_class_of_its_type_name_and_refuses_others():
    g = Graph()
    n = g.create_node("n")
    pub = n.create_publisher(String, "/t")
    got = []
    n.create_subscription(OtherString, "/t", lambda m: got.append(m.data))
    pub.publish(OtherString("wire"))
    pub.publish(String("graph"))
    assert got == ["wire", "graph"]
    with pytest.raises(GraphError, match="std_msgs/msg/String"):
        pub.publish(Unnamed("x"))
    with pytest.raises(GraphError):
        n.create_subscription(Unnamed, "/t", print)


def test_qos_is_kept_on_the_topics_endpoints():
    g = Graph()
    cam = g.create_node("cam")
    cam.create_publisher(Image, "/img", qos_profile_latest_image)
    g.create_node("app").create_subscription(Image, "/img", lambda m: None, 3)
    entry = g.registry.topics["/img"]
    assert entry.type_name == "sensor_msgs/msg/Image"
    assert entry.publishers[0].node == "cam"
    assert entry.publishers[0].qos.depth == 1
    assert entry.publishers[0].qos.reliability is ReliabilityPolicy.BEST_EFFORT
    assert entry.subscriptions[0].qos == QoSProfile(depth=3)
    with pytest.raises(ConfigError):
        as_qos("deep")


def test_describe_lists_nodes_topics_services_and_parameters():
    g = Graph()
    app = g.create_node("app")
    app.create_publisher(String, "~/events")
    app.create_service(SetBool, "~/enable", lambda req, resp: resp)
    app.declare_parameter("speed", 0.5)
    d = g.describe()
    assert d["nodes"] == ["app"]
    assert d["topics"][0]["name"] == "/app/events" and d["topics"][0]["type"] == "std_msgs/msg/String"
    assert d["topics"][0]["publishers"][0]["qos"]["reliability"] == "reliable"
    assert d["services"] == [{"name": "/app/enable", "type": "std_srvs/srv/SetBool", "node": "app"}]
    assert d["parameters"] == {"app": {"speed": 0.5}}
    assert g.topic_names_and_types() == [("/app/events", ["std_msgs/msg/String"])]


def test_parameters_are_declared_before_use():
    g = Graph()
    n = g.create_node("n")
    assert n.declare_parameter("rate", 30).value == 30
    with pytest.raises(GraphError):
        n.declare_parameter("rate", 10)
    with pytest.raises(GraphError):
        n.get_parameter("nope")
    from armsight.graph import Parameter

    n.set_parameters([Parameter("rate", 15)])
    assert n.get_parameter("rate").value == 15


def test_destroyed_endpoints_leave_the_registry():
    g = Graph()
    n = g.create_node("n")
    sub = n.create_subscription(String, "/t", lambda m: None)
    n.create_service(Trigger, "~/go", lambda req, resp: resp)
    assert g.count_subscribers("/t") == 1
    n.destroy_subscription(sub)
    assert g.count_subscribers("/t") == 0 and g.registry.topics["/t"].subscriptions == []
    n.destroy_node()
    assert g.service_names() == [] and g.node_names() == []
