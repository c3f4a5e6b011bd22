import json

import numpy as np
import pytest

from armsight.wire import deserialize, serialize
from armsight.wire.msgs.armsight_msgs import Event
from armsight.wire.msgs.builtin_interfaces import Time


def test_an_event_carries_its_fields_as_json():
    e = Event.of(12.25, "color_sorting", "placed", label="red", x=np.float64(0.15), pulses=np.array([500, 400]))
    assert e.stamp == Time(12, 250_000_000)
    assert json.loads(e.fields_json) == {"label": "red", "x": 0.15, "pulses": [500, 400]}
    back = deserialize(serialize(e), Event)
    assert back.fields() == {"label": "red", "x": 0.15, "pulses": [500, 400]} and back.event == "placed"
    assert Event().fields() == {}


def test_fields_that_are_not_json_are_refused():
    with pytest.raises(TypeError):
        Event.of(0.0, "app", "odd", thing=object())
    with pytest.raises(ValueError):
        Event.of(0.0, "app", "odd", x=float("nan"))
