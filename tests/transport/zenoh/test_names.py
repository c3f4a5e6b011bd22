"""Key expressions and names against the bytes an rmw_zenoh (Jazzy) peer puts on the wire."""

import pytest

from armsight.errors import ConfigError
from armsight.transport.zenoh import names
from armsight.transport.zenoh.errors import WireFormatError

IMAGE_HASH = "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47"
TRIGGER_HASH = "RIHS01_eeff2cd6fa5ad9d27cdf4dec64818317839b62f212a91e6b5304b634b2062c5f"


def test_image_topic_key_matches_rmw_zenoh():
    key = names.key_expr(0, "/depth_cam/rgb/image_raw", "sensor_msgs/msg/Image", IMAGE_HASH)
    assert key == ("0/depth_cam/rgb/image_raw/sensor_msgs::msg::dds_::Image_/"
                   "RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47")


def test_trigger_service_key_matches_rmw_zenoh():
    key = names.key_expr(0, "/controller_manager/init_finish", "std_srvs/srv/Trigger", TRIGGER_HASH)
    assert key == ("0/controller_manager/init_finish/std_srvs::srv::dds_::Trigger_/"
                   "RIHS01_eeff2cd6fa5ad9d27cdf4dec64818317839b62f212a91e6b5304b634b2062c5f")


def test_humble_puts_its_placeholder_where_the_hash_goes():
    key = names.key_expr(3, "/servo_controller", "servo_controller_msgs/msg/ServosPosition", "ignored",
                         distro="humble")
    assert key == "3/servo_controller/servo_controller_msgs::msg::dds_::ServosPosition_/TypeHashNotSupported"


@pytest.mark.parametrize("ros_type,dds", [
    ("sensor_msgs/msg/Image", "sensor_msgs::msg::dds_::Image_"),
    ("std_srvs/srv/Trigger", "std_srvs::srv::dds_::Trigger_"),
    ("servo_controller_msgs/msg/ServosPosition", "servo_controller_msgs::msg::dds_::ServosPosition_"),
])
def test_type_names_round_trip(ros_type, dds):
    assert names.dds_type_name(ros_type) == dds
    assert names.ros_type_name(dds) == ros_type


@pytest.mark.parametrize("bad", ["Image", "sensor_msgs/Image", "sensor_msgs/action/Move", "a/msg/B/c", ""])
def test_bad_type_names_are_config_errors(bad):
    with pytest.raises(ConfigError):
        names.dds_type_name(bad)


@pytest.mark.parametrize("bad", ["sensor_msgs::msg::Image", "sensor_msgs::msg::dds_::Image", "x"])
def test_bad_wire_type_names_are_wire_errors(bad):
    with pytest.raises(WireFormatError):
        names.ros_type_name(bad)


@pytest.mark.parametrize("bad", ["depth_cam/rgb", "~/set_target", "/a//b", "/a/", "/", "/1abc", "/a b"])
def test_key_needs_a_fully_qualified_name(bad):
    with pytest.raises(ConfigError, match="fully qualified"):
        names.key_expr(0, bad, "sensor_msgs/msg/Image", IMAGE_HASH)


@pytest.mark.parametrize("bad", ["RIHS01_D31D", "RIHS02_" + "0" * 64, IMAGE_HASH.upper(), "TypeHashNotSupported"])
def test_hashing_distros_need_a_rihs01_hash(bad):
    with pytest.raises(ConfigError, match="RIHS01"):
        names.key_expr(0, "/a", "std_msgs/msg/Bool", bad)


def test_unknown_distro_names_the_setting():
    with pytest.raises(ConfigError, match="ros_distro"):
        names.key_expr(0, "/a", "std_msgs/msg/Bool", IMAGE_HASH, distro="foxy")


def test_domain_id_from_the_environment():
    assert names.domain_id_from_env({}) == 0
    assert names.domain_id_from_env({"ROS_DOMAIN_ID": ""}) == 0
    assert names.domain_id_from_env({"ROS_DOMAIN_ID": " 42 "}) == 42
    for bad in ("-1", "one", "1.5"):
        with pytest.raises(ConfigError, match="ROS_DOMAIN_ID"):
            names.domain_id_from_env({"ROS_DOMAIN_ID": bad})


def test_domain_id_goes_first_in_the_key():
    key = names.key_expr(names.domain_id_from_env({"ROS_DOMAIN_ID": "7"}), "/a", "std_msgs/msg/Bool", IMAGE_HASH)
    assert key.startswith("7/a/std_msgs::msg::dds_::Bool_/")


@pytest.mark.parametrize("name,chunk", [("", "%"), ("/", "%"), ("/arm", "%arm"),
                                        ("/depth_cam/rgb/image_raw", "%depth_cam%rgb%image_raw")])
def test_mangling(name, chunk):
    assert names.mangle(name) == chunk


def test_unmangling():
    assert names.unmangle_namespace("%") == "/"
    assert names.unmangle_namespace("%arm%left") == "/arm/left"
    assert names.unmangle_enclave("%") == ""
    assert names.unmangle_enclave("%secure") == "/secure"
    assert names.unmangle_name("%depth_cam%rgb%image_raw") == "/depth_cam/rgb/image_raw"
