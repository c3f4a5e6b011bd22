"""Shared flag parsing of the ``armsight robot`` kinematics commands (number lists, the profile)."""

from __future__ import annotations

import argparse

from armsight.bringup.world import add_profile_argument as _add_profile
from armsight.errors import ConfigError
from armsight.robot.profile import RobotProfile
from armsight.robot.profile_registry import get_profile
from armsight.validate import NEGATIVE_VALUES


def allow_negative_lists(parser: argparse.ArgumentParser) -> None:
    """Let ``--pitch-range -90,90`` through (argparse would read ``-90,90`` as an option)."""
    parser._negative_number_matcher = NEGATIVE_VALUES  # argparse has no public switch for this


def numbers(text: str, n: int, key: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(f"expected {n} comma-separated numbers", key=key, value=text) from None
    if len(values) != n:
        raise ConfigError(f"expected {n} comma-separated numbers", key=key, value=text)
    return values


def add_profile_argument(parser: argparse.ArgumentParser) -> None:
    _add_profile(parser)
    parser.add_argument("--sliding-rail", action="store_true", help="same as --profile jetarm_rail")


def profile_from(args: argparse.Namespace) -> RobotProfile:
    if getattr(args, "sliding_rail", False):
        if args.profile.name not in ("jetarm", "jetarm_rail"):
            raise ConfigError("--sliding-rail is the JetArm's rail; drop it or --profile", key="--sliding-rail",
                              value=args.profile.name)
        return get_profile("jetarm_rail")
    return args.profile
