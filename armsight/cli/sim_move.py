"""move the simulated arm and read the pulses back

One bus move of servos 1..5 (and the gripper, servo 10) over ``--duration`` seconds, then the arm is
left to settle; the pulses are read back from the simulated joints and the tool position comes from the
simulator (and, for comparison, from forward kinematics of the read-back pulses).
"""

from __future__ import annotations

import argparse
import json

from armsight.cli.sim_common import add_scenario_arguments, parse_pulses, scenario_from_args
from armsight.validate import OUT_DIR, non_negative, positive


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--pulses", required=True, help="five pulses for servos 1..5, e.g. 500,520,210,50,500")
    parser.add_argument("--gripper", type=int, default=None,
                        help="gripper pulse (the profile's range: 200 open .. 700 closed)")
    parser.add_argument("--duration", type=positive(), default=1.0, help="move duration in seconds")
    parser.add_argument("--settle", type=non_negative(), default=0.5, help="seconds to wait after the move")
    parser.add_argument("--start", default=None, help="five start pulses (default: the home pose)")
    parser.add_argument("--out", type=OUT_DIR, default=None, help="write wrist.png, overview.png, scene.json here")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    add_scenario_arguments(parser, blocks_default=0)


def main(args: argparse.Namespace) -> int:
    from armsight.bringup.sim_world import open_workcell
    from armsight.errors import ConfigError
    from armsight.robot.kinematics import forward_kinematics_pulses

    pulses = parse_pulses(args.pulses, 5, "--pulses")
    g = args.profile.gripper
    if args.gripper is not None and not g.pulse_in_range(args.gripper):
        raise ConfigError(f"the gripper takes pulses {g.pulse_min}..{g.pulse_max}", key="--gripper",
                          value=args.gripper)
    if not 0.0 < args.duration <= 30.0:
        raise ConfigError("duration must be in (0, 30] seconds", key="--duration", value=args.duration)
    scenario = scenario_from_args(args)
    with open_workcell(scenario, args.profile) as cell:
        profile = cell.profile
        start = parse_pulses(args.start, 5, "--start") if args.start else list(profile.poses.home)
        cell.set_pose(start, gripper=profile.gripper.open_pulse)
        t0 = cell.now()
        targets = [(sid, p) for sid, p in zip(profile.arm_servo_ids, pulses, strict=True)]
        if args.gripper is not None:
            targets.append((profile.gripper.servo_id, args.gripper))
        cell.bus.move(args.duration, targets)
        cell.clock.sleep(args.duration + max(0.0, args.settle))
        ids = [*profile.arm_servo_ids, profile.gripper.servo_id]
        read = cell.bus.read_positions(ids)
        tool = cell.T_world_tool()[:3, 3]
        fk = forward_kinematics_pulses([read[i] for i in profile.arm_servo_ids], profile)
        result = {
            "commanded": {str(sid): p for sid, p in targets},
            "pulses": [read[i] for i in profile.arm_servo_ids],
            "gripper": read[profile.gripper.servo_id],
            "read_back": {str(k): v for k, v in read.items()},
            "tool_position": [round(float(v), 6) for v in tool],
            "tool_position_fk": [round(float(v), 6) for v in fk.position],
            "pitch_deg": round(fk.pitch_deg, 3),
            "sim_time_s": round(cell.now() - t0, 6),
        }
        if args.out is not None:
            import cv2

            from armsight.sim.scene_file import write_scene

            args.out.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(args.out / "wrist.png"), cell.render_wrist())
            cv2.imwrite(str(args.out / "overview.png"), cell.render_overview())
            write_scene(args.out / "scene.json", cell)
    if args.json:
        print(json.dumps(result))
    else:
        print("pulses read back: " + ", ".join(f"{k}={v}" for k, v in result["read_back"].items()))
        print("tool position (m): " + ", ".join(f"{v:.4f}" for v in result["tool_position"]))
    return 0
