import pytest

from armsight.control.pid import (
    KCF_TRACKING_GAINS,
    PID,
    TAG_TRACKING_GAINS,
    TRACK_BASE_PULSE_RANGE,
    TRACK_HEIGHT_RANGE_M,
)
from armsight.errors import ConfigError


def run_first_order_plant(pid: PID, setpoint: float = 1.0, gain: float = 1.0, tau: float = 0.5,
                          dt: float = 0.01, seconds: float = 20.0) -> list[float]:
    """dy/dt = (gain * u - y) / tau, forward Euler; returns the output history."""
    pid.SetPoint = setpoint
    y, ys = 0.0, []
    for _ in range(int(seconds / dt)):
        u = pid.update(y, dt)
        y += dt * (gain * u - y) / tau
        ys.append(y)
    return ys


def test_p_alone_leaves_a_steady_state_error():
    kp = 2.0
    ys = run_first_order_plant(PID(kp, 0.0, 0.0))
    # the closed loop settles at kp / (1 + kp) of the set point: an error of 1 / (1 + kp) remains
    assert ys[-1] == pytest.approx(kp / (1 + kp), abs=1e-3)
    assert 1.0 - ys[-1] > 0.3


def test_pi_removes_the_steady_state_error():
    ys = run_first_order_plant(PID(2.0, 1.5, 0.0))
    assert ys[-1] == pytest.approx(1.0, abs=1e-3)


def test_pid_with_derivative_still_settles():
    ys = run_first_order_plant(PID(2.0, 1.5, 0.05))
    assert ys[-1] == pytest.approx(1.0, abs=1e-3)


def test_the_windup_clamp_holds():
    pid = PID(0.0, 1.0, 0.0, windup_guard=20.0)
    pid.SetPoint = 100.0
    for _ in range(1000):
        pid.update(0.0, 0.1)  # the integral would reach 10000 without the clamp
    assert pid.ITerm == pytest.approx(20.0)
    assert pid.output == pytest.approx(20.0)
    pid.SetPoint = -100.0
    for _ in range(1000):
        pid.update(0.0, 0.1)
    assert pid.ITerm == pytest.approx(-20.0)


def test_default_windup_guard_is_the_courses():
    assert PID(1.0, 1.0, 0.0).windup_guard == 20.0


def test_output_limits_clamp_and_anti_windup_keeps_the_integral_small():
    limited = PID(1.0, 1.0, 0.0, output_limits=(-2.0, 2.0))
    limited.SetPoint = 10.0
    for _ in range(100):
        out = limited.update(0.0, 0.1)
        assert -2.0 <= out <= 2.0
    assert out == 2.0
    # P alone already saturates the output, so the integral never grew
    assert limited.ITerm == 0.0
    # once the error flips, the output leaves the limit at once (no wound-up integral to unwind)
    limited.SetPoint = 0.0
    assert limited.update(1.0, 0.1) < 0.0


def test_derivative_is_change_of_error_over_dt():
    pid = PID(0.0, 0.0, 1.0)
    pid.SetPoint = 0.0
    pid.update(0.0, 0.1)
    assert pid.update(-0.5, 0.1) == pytest.approx(5.0)  # error 0 -> 0.5 in 0.1 s


def test_update_with_clock_time_equals_update_with_dt():
    a, b = PID(1.0, 0.5, 0.1), PID(1.0, 0.5, 0.1)
    a.SetPoint = b.SetPoint = 3.0
    a.update(0.0, now=10.0)  # first call: no time step yet
    b.update(0.0, 0.0)
    for k, fb in enumerate([0.5, 1.0, 2.0, 2.5], start=1):
        assert a.update(fb, now=10.0 + 0.05 * k) == pytest.approx(b.update(fb, 0.05))


def test_bad_arguments_raise():
    with pytest.raises(ConfigError):
        PID(1.0).update(0.0)
    with pytest.raises(ConfigError):
        PID(1.0).update(0.0, 0.1, now=1.0)
    with pytest.raises(ConfigError):
        PID(1.0, output_limits=(1.0, -1.0))
    with pytest.raises(ConfigError):
        PID(1.0).update(0.0, -0.1)


def test_course_gains():
    assert TAG_TRACKING_GAINS.base.P == 0.092 and TAG_TRACKING_GAINS.height.P == 0.00008
    assert KCF_TRACKING_GAINS.base.P == 0.05 and KCF_TRACKING_GAINS.height.P == 0.00006
    assert TRACK_HEIGHT_RANGE_M == (0.23, 0.30) and TRACK_BASE_PULSE_RANGE == (200, 800)
    assert TAG_TRACKING_GAINS.base.make().Kp == 0.092
