import pytest

from armsight.wire.msgs.builtin_interfaces import Time


@pytest.mark.parametrize("t,sec,nanosec", [(0.0, 0, 0), (1.5, 1, 500_000_000), (-0.25, -1, 750_000_000),
                                           (1_765_700_000.5, 1_765_700_000, 500_000_000), (2.000000001, 2, 1)])
def test_seconds_to_time_keeps_nanosec_in_range(t, sec, nanosec):
    stamp = Time.from_seconds(t)
    assert (stamp.sec, stamp.nanosec) == (sec, nanosec)
    assert Time.from_nanoseconds(stamp.to_nanoseconds()) == stamp
    assert abs(stamp.to_seconds() - t) < 1e-6
