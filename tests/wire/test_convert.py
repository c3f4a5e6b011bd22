from __future__ import annotations

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from armsight.errors import ConfigError
from armsight.wire import message_names
from armsight.wire.convert import from_dict, to_dict, to_yaml
from armsight.wire.msgs.builtin_interfaces import Time
from armsight.wire.msgs.sensor_msgs import CameraInfo, Image
from armsight.wire.msgs.servo_controller_msgs import ServoPosition, ServosPosition
from armsight.wire.msgs.std_msgs import Header
from armsight.wire.msgs.std_srvs import SetBool
from tests.wire.reference import message_values


@settings(max_examples=10, suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(data=st.data())
@pytest.mark.parametrize("name", message_names())
def test_plain_data_and_yaml_round_trip(name: str, data: st.DataObject) -> None:
    msg = data.draw(message_values(name))
    plain = to_dict(msg)
    assert from_dict(name, plain) == msg
    assert from_dict(name, yaml.safe_load(to_yaml(msg, array_limit=None))) == msg


def test_a_service_call_argument_like_ros2s() -> None:
    assert from_dict("std_srvs/srv/SetBool_Request", yaml.safe_load("{data: false}")) == SetBool.Request(False)
    assert from_dict(SetBool.Request, None) == SetBool.Request()
    cmd = from_dict(ServosPosition, yaml.safe_load(
        "{duration: 1, position_unit: pulse, position: [{id: 1, position: 500}, {id: 2, position: 250.5}]}"))
    assert cmd == ServosPosition(1.0, "pulse", [ServoPosition(1, 500.0), ServoPosition(2, 250.5)])


def test_echo_summarises_long_arrays_as_ros2_does() -> None:
    img = Image(Header(Time(1, 2), "cam"), 480, 640, "bgr8", 0, 1920, np.zeros(921_600, np.uint8))
    echoed = yaml.safe_load(to_yaml(img))
    assert echoed["header"] == {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "cam"}
    assert echoed["data"] == "<sequence type: uint8, length: 921600>"
    assert to_dict(CameraInfo(), array_limit=4)["k"] == "<array type: double[9]>"
    assert to_dict(CameraInfo(), array_limit=9)["k"] == [0.0] * 9


@pytest.mark.parametrize("values,what", [
    ({"dat": True}, "no field 'dat'"),
    ({"data": "yes"}, "true or false"),
])
def test_bad_values_name_the_field(values: dict, what: str) -> None:
    with pytest.raises(ConfigError, match=what):
        from_dict(SetBool.Request, values)


@pytest.mark.parametrize("values,what", [
    ({"k": [1.0] * 8}, "needs 9"),
    ({"header": {"stamp": {"sec": 1.5}}}, r"CameraInfo.header.stamp.sec must be an integer"),
    ({"d": "abc"}, "must be a list"),
    ({"roi": {"do_rectify": 1}}, "roi.do_rectify"),
    ({"height": 2**40}, "out of uint32"),
])
def test_bad_nested_values_name_the_path(values: dict, what: str) -> None:
    with pytest.raises(ConfigError, match=what):
        from_dict(CameraInfo, values)
