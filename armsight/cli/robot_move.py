"""move the real arm with one bus-servo move frame, then read the positions back.

``armsight robot move --robot board:/dev/rrc --pulses 500,520,210,50,500 --gripper 200 --duration 1.5``
reads the servos' positions, sends one move frame for servos 1..5 (and the gripper's 10 with ``--gripper``),
waits for the move to end, reads the positions back and prints start, target, position and difference. A
servo that does not answer is named. Pulses outside a joint's limits are refused before anything moves.
"""

from __future__ import annotations

import argparse
import logging

from armsight.bringup.world import add_profile_argument
from armsight.errors import ConfigError
from armsight.robot.profile import RobotProfile
from armsight.validate import non_negative, positive

TOLERANCE = 10  # pulses; a bus servo settles within a few


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", required=True, metavar="board:PORT", help="the controller board, board:/dev/rrc")
    parser.add_argument("--pulses", required=True, metavar="P1,P2,P3,P4,P5", help="pulses of servos 1..5")
    parser.add_argument("--gripper", type=int, default=None, metavar="G", help="gripper pulse (200 open, 700 shut)")
    parser.add_argument("--duration", type=positive(), required=True, metavar="S",
                        help="seconds the move takes (the board takes 0.02..30)")
    parser.add_argument("--timeout", type=positive(), default=0.2, help="seconds to wait for each reply (default 0.2)")
    parser.add_argument("--settle", type=non_negative(), default=0.3,
                        help="seconds to wait after the move before reading back (default 0.3)")
    add_profile_argument(parser)


def parse_targets(pulses: str, gripper: int | None, profile: RobotProfile) -> list[tuple[int, int]]:
    try:
        values = [int(s) for s in pulses.split(",")]
    except ValueError:
        raise ConfigError("expected five integers P1,P2,P3,P4,P5", key="--pulses", value=pulses) from None
    if len(values) != len(profile.joints):
        raise ConfigError("expected five integers P1,P2,P3,P4,P5", key="--pulses", value=pulses)
    targets = []
    for j, p in zip(profile.joints, values, strict=True):
        if not j.pulse_in_range(p) or not j.within_limits(j.angle_deg(p)):
            lo, hi = sorted((float(j.pulse(j.lower_deg)), float(j.pulse(j.upper_deg))))
            lo, hi = max(j.pulse_min, round(lo)), min(j.pulse_max, round(hi))
            raise ConfigError(f"servo {j.servo_id} ({j.description}) takes pulses {lo}..{hi}", key="--pulses",
                              value=p)
        targets.append((j.servo_id, p))
    if gripper is not None:
        g = profile.gripper
        if not g.pulse_in_range(gripper):
            raise ConfigError(f"the gripper takes pulses {g.pulse_min}..{g.pulse_max}", key="--gripper",
                              value=gripper)
        targets.append((g.servo_id, gripper))
    return targets


def main(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.WARNING, format="armsight: %(message)s")
    from armsight.bringup.real_world import DURATION_MAX_S, DURATION_MIN_S, open_board

    profile = args.profile
    targets = parse_targets(args.pulses, args.gripper, profile)
    ids = [sid for sid, _ in targets]
    top_speed = profile.max_speed_deg_per_s / profile.joints[0].deg_per_pulse  # pulses per second
    with open_board(args.robot, servo_ids=profile.all_servo_ids, read_timeout_s=args.timeout) as bus:
        start = bus.read_positions(ids)  # every servo answers before anything moves
        bus.move(args.duration, targets)
        # The servos take the duration, or longer when that would beat their top speed.
        longest = max(abs(target - start[sid]) for sid, target in targets) / top_speed
        # Listening meanwhile: a board that goes away ends the wait at once.
        bus.wait(max(min(max(args.duration, DURATION_MIN_S), DURATION_MAX_S), longest) + max(0.0, args.settle))
        got = bus.read_positions(ids)
    print(f"{'servo':>5} {'from':>6} {'target':>7} {'read':>6} {'diff':>5}")
    off = []
    for sid, target in targets:
        diff = got[sid] - target
        print(f"{sid:>5} {start[sid]:>6} {target:>7} {got[sid]:>6} {diff:>+5}")
        if abs(diff) > TOLERANCE:
            off.append(sid)
    if off:
        print(f"servo(s) {', '.join(map(str, off))} did not reach the target (more than {TOLERANCE} pulses off): "
              "blocked, too heavy a load, or a low supply (try armsight robot doctor)")
        return 1
    return 0
