"""``topic hz``'s figures from arrival times (the command itself is tested live in test_ros2_commands)."""

import pytest

from armsight.cli.topic_hz import rate_report


def test_rate_over_the_intervals():
    report = rate_report("/t", [0, 100_000_000, 300_000_000, 400_000_000])  # 0.1 s, 0.2 s, 0.1 s
    assert report.window == 3
    assert report.average_rate == pytest.approx(1 / (0.4 / 3))
    assert (report.min_s, report.max_s) == pytest.approx((0.1, 0.2))
    assert report.std_dev_s == pytest.approx((((0.1 - 0.4 / 3) ** 2 * 2 + (0.2 - 0.4 / 3) ** 2) / 3) ** 0.5)
    assert report.text().splitlines() == [
        "average rate: 7.500", "\tmin: 0.100s max: 0.200s std dev: 0.04714s window: 3"]


def test_too_few_arrivals_give_no_report():
    assert rate_report("/t", []) is None
    assert rate_report("/t", [5]) is None
    assert rate_report("/t", [5, 5]) is None
