"""check the controller board and every servo: position, voltage and temperature of each, one beep.

``armsight robot doctor --robot board:/dev/rrc`` connects to the board, reads every servo's position, supply
voltage and temperature, beeps once, prints a table and then what is wrong (a servo that does not answer, a
low supply, a hot servo, a joint outside its limits). Exit status 0 when all is well, 1 when not.
"""

from __future__ import annotations

import argparse
import logging
import sys
from dataclasses import dataclass

from armsight.bringup.world import add_profile_argument
from armsight.errors import ConfigError
from armsight.robot.profile import RobotProfile
from armsight.validate import positive

# Bus servos (HTD-35H, HTS-35H, HX-12H, HTS-21H) want a 9..12.6 V supply; the board's adapter gives 12 V.
VOLTAGE_MIN = 9.0
VOLTAGE_MAX = 12.8
TEMPERATURE_MAX = 70  # degrees C; the servos cut out at their limit (85 by default)


@dataclass
class ServoCheck:
    servo_id: int
    name: str
    position: int | None = None
    voltage: float | None = None
    temperature: int | None = None
    error: str | None = None
    error_kind: str = "servo"  # what ServoNoAnswer.kind said: "servo", "link" or "silent"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", required=True, metavar="board:PORT", help="the controller board, board:/dev/rrc")
    parser.add_argument("--servos", default=None, metavar="IDS",
                        help="comma-separated servo ids (default: the arm's 1-5 and the gripper's 10)")
    parser.add_argument("--timeout", type=positive(), default=0.1, help="seconds to wait for each reply (default 0.1)")
    parser.add_argument("--no-beep", action="store_true", help="do not beep")
    add_profile_argument(parser)


def parse_ids(text: str | None, profile: RobotProfile) -> tuple[int, ...]:
    if text is None:
        return profile.all_servo_ids
    try:
        ids = tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise ConfigError("expected comma-separated servo ids", key="--servos", value=text) from None
    if not ids or any(not 0 <= i <= 253 for i in ids):
        raise ConfigError("servo ids are 0..253", key="--servos", value=text)
    return ids


def servo_name(servo_id: int, profile: RobotProfile) -> str:
    if servo_id == profile.gripper.servo_id:
        return "gripper"
    for j in profile.joints:
        if j.servo_id == servo_id:
            return f"{j.name} {j.description}"
    return "?"


def diagnose(checks: list[ServoCheck], battery_v: float | None, profile: RobotProfile) -> list[str]:
    """What is wrong, one line each (empty: nothing)."""
    problems = []
    if battery_v is not None and battery_v < VOLTAGE_MIN:
        problems.append(f"the board reports a {battery_v:.1f} V supply: below {VOLTAGE_MIN:g} V, the servos are "
                        "weak or stall; charge the battery or plug in the 12 V adapter")
    for c in checks:
        who = f"servo {c.servo_id} ({c.name})"
        if c.error is not None:
            if c.error_kind == "servo":
                problems.append(f"{who} does not answer: check its cable and that the board's servo power is on "
                                f"({c.error})")
            elif c.error_kind == "silent":
                problems.append(f"{who} does not answer because the board itself is silent: is it powered, or "
                                f"was it resetting? ({c.error})")
            else:
                problems.append(f"{who} does not answer: its replies were lost or garbled on the USB link (a "
                                f"loose or long USB cable, noise), not the servo's cable ({c.error})")
            continue
        if c.voltage is not None and c.voltage < VOLTAGE_MIN:
            problems.append(f"{who}: supply {c.voltage:.2f} V is low (bus servos want {VOLTAGE_MIN:g}-12.6 V); "
                            "charge the battery or plug in the 12 V adapter")
        elif c.voltage is not None and c.voltage > VOLTAGE_MAX:
            problems.append(f"{who}: supply {c.voltage:.2f} V is high (bus servos want {VOLTAGE_MIN:g}-12.6 V)")
        if c.temperature is not None and c.temperature >= TEMPERATURE_MAX:
            problems.append(f"{who}: {c.temperature} C is hot (>= {TEMPERATURE_MAX} C); let it cool, and check "
                            "that nothing blocks the joint")
        spec = (profile.gripper if c.servo_id == profile.gripper.servo_id
                else profile.joint(c.servo_id) if c.servo_id in profile.arm_servo_ids else None)
        if c.position is not None and spec is not None:
            if not spec.pulse_in_range(c.position):
                problems.append(f"{who}: position {c.position} is outside {spec.pulse_min}..{spec.pulse_max}; "
                                "its offset or its horn may be off")
            elif c.servo_id in profile.arm_servo_ids:
                j = profile.joint(c.servo_id)
                if not j.within_limits(j.angle_deg(c.position)):
                    lo, hi = sorted((float(j.pulse(j.lower_deg)), float(j.pulse(j.upper_deg))))
                    problems.append(f"{who}: position {c.position} is outside the joint's limits (pulses "
                                    f"{lo:.0f}..{hi:.0f}); move it back before running an app")
    return problems


def _fmt(value: object, spec: str, unit: str = "") -> str:
    return "-" if value is None else f"{value:{spec}}{unit}"


def main(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.WARNING, format="armsight: %(message)s")
    from armsight.bringup.real_world import ServoNoAnswer, open_board

    ids = parse_ids(args.servos, args.profile)
    checks: list[ServoCheck] = []
    with open_board(args.robot, servo_ids=ids, read_timeout_s=args.timeout) as bus:
        for sid in ids:
            c = ServoCheck(sid, servo_name(sid, args.profile))
            try:
                c.position = bus.read_position(sid)
                c.voltage = bus.read_voltage(sid)
                c.temperature = bus.read_temperature(sid)
            except ServoNoAnswer as exc:
                c.error = f"{exc.quantity} read: {exc.reason}"
                c.error_kind = exc.kind
            checks.append(c)
        if not args.no_beep:
            bus.beep()
        battery = bus.battery_mv / 1000.0 if bus.battery_mv is not None else None

    print(f"controller board on {bus.port}" + (f", supply {battery:.2f} V" if battery is not None else ""))
    print(f"{'servo':>5}  {'joint':<22} {'position':>8} {'voltage':>8} {'temp':>5}  status")
    for c in checks:
        status = "no answer" if c.error else "ok"
        print(f"{c.servo_id:>5}  {c.name:<22} {_fmt(c.position, 'd'):>8} {_fmt(c.voltage, '.2f', ' V'):>8} "
              f"{_fmt(c.temperature, 'd', ' C'):>5}  {status}")
    problems = diagnose(checks, battery, args.profile)
    if not problems:
        print("all good")
        return 0
    print("what is wrong:")
    for p in problems:
        print(f"  - {p}")
    sys.stdout.flush()
    return 1
