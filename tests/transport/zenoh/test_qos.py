"""The QoS field of a liveliness token."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from armsight.transport.zenoh.errors import WireFormatError
from armsight.transport.zenoh.qos import (
    IMAGE_QOS,
    INFINITE,
    RELIABLE_QOS,
    Durability,
    Duration,
    History,
    Liveliness,
    QoSProfile,
    Reliability,
)


def test_reliable_volatile_keep_last_10_is_the_string_rmw_zenoh_writes():
    assert QoSProfile().to_keyexpr() == "::,10:,:,:,,"
    assert RELIABLE_QOS.to_keyexpr() == "::,10:,:,:,,"


def test_parsing_the_seen_field():
    qos = QoSProfile.from_keyexpr("::,10:,:,:,,")
    assert (qos.reliability, qos.durability, qos.history, qos.depth) == (
        Reliability.RELIABLE, Durability.VOLATILE, History.KEEP_LAST, 10)
    assert qos.deadline == qos.lifespan == qos.liveliness_lease_duration == INFINITE
    assert qos.liveliness == Liveliness.AUTOMATIC


def test_images_are_best_effort_keep_last_1():
    assert IMAGE_QOS.best_effort
    assert IMAGE_QOS.depth == 1 and IMAGE_QOS.history == History.KEEP_LAST
    assert IMAGE_QOS.to_keyexpr() == "2::,1:,:,:,,"


def test_non_defaults_are_rmw_enum_numbers():
    qos = QoSProfile(durability=Durability.TRANSIENT_LOCAL, history=History.KEEP_ALL, depth=42,
                     deadline=Duration(1, 500), liveliness=Liveliness.MANUAL_BY_TOPIC,
                     liveliness_lease_duration=Duration(2, 0))
    assert qos.to_keyexpr() == ":1:2,:1,500:,:3,2,0"


@pytest.mark.parametrize("bad", ["", "::,10:,:,:", "::10:,:,:,,", "x::,10:,:,:,,", "::,-1:,:,:,,", "9::,1:,:,:,,",
                                 "::,10:,:,:,,,"])
def test_malformed_fields_are_wire_errors(bad):
    with pytest.raises(WireFormatError):
        QoSProfile.from_keyexpr(bad)


durations = st.builds(Duration, st.integers(0, 2**33), st.integers(0, 999_999_999)) | st.just(INFINITE)


@given(st.builds(QoSProfile, st.sampled_from(Reliability), st.sampled_from(Durability), st.sampled_from(History),
                 st.integers(0, 10_000), durations, durations, st.sampled_from(Liveliness), durations))
def test_round_trip(qos):
    text = qos.to_keyexpr()
    assert "/" not in text  # it is one chunk of a token key
    assert QoSProfile.from_keyexpr(text) == qos
