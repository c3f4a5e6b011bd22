"""Inverse kinematics with the pose-target pitch search: pulses for servos 1..5, or why not.

Exit status 0 reachable, 1 unreachable (with the reason), 2 bad input (a pitch outside --pitch-range)."""

from __future__ import annotations

import argparse
import json

from armsight.cli._kinematics_args import add_profile_argument, allow_negative_lists, numbers, profile_from
from armsight.errors import ConfigError
from armsight.robot.pose_target import set_pose_target
from armsight.validate import positive

EXIT_UNREACHABLE = 1  # the answer is "no": not bad input (2), but not a solution either


def add_arguments(parser: argparse.ArgumentParser) -> None:
    allow_negative_lists(parser)
    parser.add_argument("--position", required=True, metavar="X,Y,Z", help="tool point, metres, world frame")
    parser.add_argument("--pitch", type=float, default=80.0, help="requested pitch, degrees (90 = straight down)")
    parser.add_argument("--pitch-range", default="-90,90", metavar="MIN,MAX",
                        help="absolute pitch bounds of the search, degrees")
    parser.add_argument("--resolution", type=positive(), default=1.0, help="pitch step of the search, degrees")
    parser.add_argument("--roll", type=float, default=0.0, help="wrist roll, degrees")
    parser.add_argument("--current", default=None, metavar="P1,P2,P3,P4,P5",
                        help="current pulses (the closest solution to them wins); default: the home pose")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_profile_argument(parser)


def main(args: argparse.Namespace) -> int:
    profile = profile_from(args)
    position = numbers(args.position, 3, "--position")
    pitch_range = numbers(args.pitch_range, 2, "--pitch-range")
    lo, hi = sorted(pitch_range)
    if not lo <= args.pitch <= hi:
        raise ConfigError(f"the pitch must be within --pitch-range {lo:g}..{hi:g}", key="--pitch", value=args.pitch)
    current = list(profile.poses.home) if args.current is None else numbers(args.current, 5, "--current")
    res = set_pose_target(position, args.pitch, pitch_range, args.resolution, current, roll=args.roll,
                          profile=profile)
    if args.json:
        print(json.dumps({"reachable": res.reachable, "pulses": list(res.pulses) if res.pulses else None,
                          "pitch_deg": res.pitch_deg, "reason": res.reason}))
        return 0 if res.reachable else EXIT_UNREACHABLE
    where = ", ".join(f"{v:g}" for v in position)
    if not res.reachable:
        print(f"({where}) at pitch {args.pitch:g} in [{pitch_range[0]:g}, {pitch_range[1]:g}]: "
              f"unreachable ({res.reason})")
        return EXIT_UNREACHABLE
    print(f"({where}) reachable at pitch {res.pitch_deg:g} deg (requested {args.pitch:g}; "
          f"{res.pitches_tried} pitch(es) tried)")
    print(f"pulses      {', '.join(str(p) for p in res.pulses)}   (servos 1..5)")
    print(f"angles      {', '.join(f'{a:+.2f}' for a in res.angles_deg)}   deg")
    print(f"change      {res.variation:g} pulses from {', '.join(f'{c:g}' for c in current)}")
    return 0
