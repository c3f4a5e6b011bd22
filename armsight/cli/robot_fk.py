"""Forward kinematics from pulses: tool position, pitch/roll/yaw, the 4x4 tool pose."""

from __future__ import annotations

import argparse
import json

from armsight.cli._kinematics_args import add_profile_argument, numbers, profile_from
from armsight.errors import ConfigError
from armsight.robot.kinematics import forward_kinematics_pulses


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--pulses", required=True, metavar="P1,P2,P3,P4,P5", help="pulses of servos 1..5")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_profile_argument(parser)


def main(args: argparse.Namespace) -> int:
    profile = profile_from(args)
    pulses = numbers(args.pulses, len(profile.joints), "--pulses")
    for j, p in zip(profile.joints, pulses, strict=True):
        if not j.pulse_in_range(p):
            raise ConfigError(f"pulses must lie in {j.pulse_min}..{j.pulse_max}", key="--pulses", value=args.pulses)
    pose = forward_kinematics_pulses(pulses, profile)
    out = {
        "position": [float(v) for v in pose.position],
        "pitch_deg": pose.pitch_deg,
        "roll_deg": pose.roll_deg,
        "yaw_deg": pose.yaw_deg,
        "T_world_tool": pose.T_world_tool.tolist(),
    }
    if args.json:
        print(json.dumps(out))
        return 0
    x, y, z = pose.position
    print(f"pulses      {', '.join(f'{p:g}' for p in pulses)}")
    print(f"position    x {x:+.4f}  y {y:+.4f}  z {z:+.4f}  m")
    print(f"pitch {pose.pitch_deg:+.2f}  roll {pose.roll_deg:+.2f}  yaw {pose.yaw_deg:+.2f}  deg")
    print("T_world_tool")
    for row in pose.T_world_tool:
        print("   " + "  ".join(f"{v:+.4f}" for v in row))
    return 0
