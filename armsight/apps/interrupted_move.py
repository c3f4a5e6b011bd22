"""A move a network drop cut short, and how it is sent again (``--robot remote``).

When the network between a remote app and the world's nodes drops, the world's servo controller stops the arm
where it is (its commands stopped arriving) and forgets the goals it had. The app's clock follows ``/clock``,
so when the link is back the simulated time has jumped on and the app's wait for the ramp is long over: left
alone, its sequence would go on from wherever the arm stopped (a grasp closed half way down a descent). The app
(:class:`armsight.apps.base.App`) therefore remembers its last command (:class:`SentMove`) and, once the world
is back, sends it again when the world no longer holds its goals and the arm is not at them: the same goals,
over :func:`resend_duration`, and its sequence waits for that ramp to end before it goes on. Whether the ramp
had ended by the servo states does not decide it: the servos trail their ramp (some 0.05 s in the simulator),
and a stop in that time leaves the arm short of its goals too.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field

from armsight.robot.profile import RobotProfile

# A servo read back this close to its goal is there (read-back noise and settling): nothing to finish.
AT_GOAL_PULSES = 3
# The bus's shortest move (the vendor clamps a move's duration to 0.02..30 s).
MIN_RAMP_S = 0.02
# How long, beyond its ramp, the app waits for a servo state to say the re-sent move has ended (a hang guard:
# over a network the command arrives late and the states later still).
RESEND_END_WAIT_S = 1.0
# After the world is back: how long the app waits for a servo state from after its return.
STATE_AFTER_RETURN_WAIT_S = 1.0


def servo_seconds(start: Mapping[int, float], targets: Sequence[tuple[int, int]], profile: RobotProfile) -> float:
    """Seconds a move from ``start`` (pulses by servo id) to ``targets`` needs with every servo at top speed."""
    worst = 0.0
    for sid, pulse in targets:
        if sid in start:
            spec = profile.gripper if sid == profile.gripper.servo_id else profile.joint(sid)
            worst = max(worst, abs(pulse - start[sid]) * spec.deg_per_pulse)
    return worst / profile.max_speed_deg_per_s


@dataclass
class SentMove:
    """One command the app sent (``servo_controller``): its goals, its ramp's length, where the servos were
    read back when it was sent (empty: unknown), and, from the servo states, the stamp of the first that
    carried its goals (``since``) and whether one stamped a ramp's length later did (``ended``)."""

    targets: tuple[tuple[int, int], ...]
    duration: float
    start: dict[int, int] = field(default_factory=dict)
    since: float | None = None
    ended: bool = False

    def held_by(self, goals: Mapping[int, int]) -> bool:
        """The servo controller's goals (a state's) are this move's."""
        return all(goals.get(sid) == pulse for sid, pulse in self.targets)

    def on_state(self, stamp: float, goals: Mapping[int, int]) -> None:
        """A servo state came: note when the controller took this move and when its ramp was over."""
        if not self.held_by(goals):
            return
        if self.since is None:
            self.since = stamp
        if stamp >= self.since + self.duration - 1e-9:
            self.ended = True

    def left_to_go(self, positions: Mapping[int, int], tolerance: int = AT_GOAL_PULSES,
                   among: Collection[int] | None = None) -> bool:
        """Some servo of the move (of ``among``, if given), read back, is not at its goal."""
        return any(sid in positions and abs(positions[sid] - pulse) > tolerance for sid, pulse in self.targets
                   if among is None or sid in among)


def resend_duration(move: SentMove, positions: Mapping[int, int], profile: RobotProfile,
                    also: Sequence[tuple[int, int]] = ()) -> float:
    """The ramp's length for sending ``move`` again from ``positions`` (read back): its duration scaled to the
    distance still to go (the servo with the most of its way left decides), at most the original, and never
    faster than the servos' top speed (the profile's ``max_speed_deg_per_s``, over ``move``'s goals and the
    goals ``also`` sent with it) nor the bus's shortest move."""
    fraction = 0.0
    for sid, pulse in move.targets:
        left = abs(pulse - positions[sid]) if sid in positions else None
        way = abs(pulse - move.start[sid]) if sid in move.start else None
        if left is None or way is None:
            fraction = 1.0  # not read back, or not when it was sent: the whole ramp
        elif way > 0:
            fraction = max(fraction, left / way)
        elif left > 0:
            fraction = 1.0
    scaled = min(move.duration, round(move.duration * min(1.0, fraction), 3))
    # whole milliseconds, the speed limit's rounded up
    limit = math.ceil(servo_seconds(positions, (*move.targets, *also), profile) * 1000.0 - 1e-6) / 1000.0
    return max(MIN_RAMP_S, scaled, limit)
