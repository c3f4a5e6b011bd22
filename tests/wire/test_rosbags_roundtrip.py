"""Every message type, services' requests and responses included, through armsight's CDR and rosbags' CDR,
byte for byte, both ways."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from armsight.wire import deserialize, message_names, serialize, service_names, service_spec
from tests.wire.reference import from_rosbags, message_values, samples, to_rosbags, typestore

SAMPLES = samples()
CASES = [(name, i) for name in sorted(SAMPLES) for i in range(len(SAMPLES[name]))]


def test_every_type_has_samples_and_every_sample_a_type() -> None:
    assert sorted(SAMPLES) == message_names()
    parts = {spec.name for s in service_names() for spec in (service_spec(s).request, service_spec(s).response)}
    assert parts <= set(SAMPLES)


def roundtrip(name: str, msg: Any) -> None:
    store = typestore()
    ours = serialize(msg)
    # ours -> rosbags reads it -> rosbags writes the same bytes -> ours reads back what we wrote
    theirs = store.deserialize_cdr(ours, name)
    assert from_rosbags(theirs, name) == msg
    again = bytes(store.serialize_cdr(theirs, name))
    assert again == ours
    assert deserialize(again, name) == msg
    # the other way: rosbags writes the same values from its own objects -> the bytes we write
    assert bytes(store.serialize_cdr(to_rosbags(msg), name)) == ours


@pytest.mark.parametrize("name,index", CASES, ids=[f"{n}[{i}]" for n, i in CASES])
def test_sample_roundtrips_through_rosbags(name: str, index: int) -> None:
    roundtrip(name, SAMPLES[name][index])


@settings(max_examples=15, suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(data=st.data())
@pytest.mark.parametrize("name", message_names())
def test_random_values_roundtrip_through_rosbags(name: str, data: st.DataObject) -> None:
    roundtrip(name, data.draw(message_values(name)))


def test_a_deserialized_image_shares_the_payload() -> None:
    msg = SAMPLES["sensor_msgs/msg/Image"][1]
    payload = bytearray(serialize(msg))
    image = deserialize(payload, "sensor_msgs/msg/Image")
    payload[-1] ^= 0xFF  # the view sees a change to the payload: no copy was made
    assert image.data[-1] == np.asarray(msg.data).reshape(-1)[-1] ^ 0xFF
