"""The course's PID controller (``shared/jetarm.md``), with output limits and anti-windup added.

``PID(P, I, D)`` with ``SetPoint``, ``update(feedback, ...)`` and ``output``, as the course writes it:

- error = SetPoint - feedback
- the integral of the error is accumulated over dt and clamped to +-``windup_guard`` (default 20)
- derivative = change of error / dt
- output = P e + I integral + D derivative

Unlike the course's version this one never reads a clock: the caller passes either the time step ``dt`` or
the current clock time ``now`` (the graph's clock), so a simulated run stays a pure function of its inputs.

Added on top: ``output_limits`` clamp the output, and while the output is held at a limit the integral does
not grow further in the direction that pushes it there (conditional integration; the ``windup_guard`` clamp
still applies as the course's outer bound).

The course's tracking gains and limits are named below (:data:`TAG_TRACKING_GAINS`, :data:`KCF_TRACKING_GAINS`,
:data:`TRACK_HEIGHT_RANGE_M`, :data:`TRACK_BASE_PULSE_RANGE`).
"""

from __future__ import annotations

from dataclasses import dataclass

from armsight.errors import ConfigError

DEFAULT_WINDUP_GUARD = 20.0


class PID:
    """A discrete PID controller, course naming: ``SetPoint``, ``update()``, ``output``."""

    def __init__(self, P: float = 0.2, I: float = 0.0, D: float = 0.0, *,  # noqa: E741
                 windup_guard: float = DEFAULT_WINDUP_GUARD,
                 output_limits: tuple[float | None, float | None] = (None, None),
                 SetPoint: float = 0.0) -> None:
        lo, hi = output_limits
        if lo is not None and hi is not None and lo > hi:
            raise ConfigError("output limits must be (low, high) with low <= high", key="output_limits",
                              value=output_limits)
        if windup_guard < 0:
            raise ConfigError("windup_guard must be >= 0", key="windup_guard", value=windup_guard)
        self.Kp = float(P)
        self.Ki = float(I)
        self.Kd = float(D)
        self.windup_guard = float(windup_guard)
        self.output_limits = (lo, hi)
        self.SetPoint = float(SetPoint)
        self.clear()

    def clear(self) -> None:
        """Forget the history (integral, last error, last time); the set point and gains stay."""
        self.PTerm = 0.0
        self.ITerm = 0.0  # the clamped integral of the error (not yet multiplied by I)
        self.DTerm = 0.0  # the derivative of the error (not yet multiplied by D)
        self.last_error: float | None = None
        self.last_time: float | None = None
        self.output = 0.0

    def _clamp_output(self, u: float) -> float:
        lo, hi = self.output_limits
        if lo is not None and u < lo:
            return lo
        if hi is not None and u > hi:
            return hi
        return u

    def update(self, feedback: float, dt: float | None = None, *, now: float | None = None) -> float:
        """One step: give ``dt`` (seconds since the last update) or ``now`` (clock time, seconds).

        With ``now`` the first call has no time step: it sets the proportional part only. Returns (and
        stores in ``output``) the new output.
        """
        if (dt is None) == (now is None):
            raise ConfigError("pass exactly one of dt and now", key="update", value=(dt, now))
        if now is not None:
            dt = 0.0 if self.last_time is None else float(now) - self.last_time
            self.last_time = float(now)
        dt = float(dt)
        if dt < 0:
            raise ConfigError("time went backwards", key="dt", value=dt)
        error = self.SetPoint - float(feedback)
        self.PTerm = self.Kp * error
        if dt > 0:
            self.DTerm = 0.0 if self.last_error is None else (error - self.last_error) / dt
            # Conditional integration: while the output sits on a limit, do not integrate further into it.
            trial = min(max(self.ITerm + error * dt, -self.windup_guard), self.windup_guard)
            unclamped = self.PTerm + self.Ki * trial + self.Kd * self.DTerm
            lo, hi = self.output_limits
            pushing = ((hi is not None and unclamped > hi and self.Ki * error > 0)
                       or (lo is not None and unclamped < lo and self.Ki * error < 0))
            if not pushing:
                self.ITerm = trial
        self.last_error = error
        self.output = self._clamp_output(self.PTerm + self.Ki * self.ITerm + self.Kd * self.DTerm)
        return self.output


@dataclass(frozen=True)
class PIDGains:
    P: float
    I: float = 0.0  # noqa: E741
    D: float = 0.0

    def make(self, **kwargs) -> PID:
        return PID(self.P, self.I, self.D, **kwargs)


@dataclass(frozen=True)
class TrackingGains:
    """Gains of a tracker's two loops: the base (pulses per pixel of x error, per frame) and the height
    (metres per pixel of y error, per frame). Both loops are incremental: the output is added each frame."""

    base: PIDGains
    height: PIDGains


# The course's gains (jetarm.md: "The PID the course uses").
TAG_TRACKING_GAINS = TrackingGains(base=PIDGains(0.092), height=PIDGains(0.00008))
KCF_TRACKING_GAINS = TrackingGains(base=PIDGains(0.05), height=PIDGains(0.00006))
# The tracked height stays inside this range (metres) and the base pulse inside this one.
TRACK_HEIGHT_RANGE_M = (0.23, 0.30)
TRACK_BASE_PULSE_RANGE = (200, 800)
