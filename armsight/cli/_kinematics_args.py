"""Shared flag parsing of the ``armsight robot`` kinematics commands (number lists, the profile)."""

from __future__ import annotations

import argparse
import re

from armsight.errors import ConfigError
from armsight.robot.profile import RobotProfile, load_profile

# argparse takes "-90,90" for an unknown option; numbers and number lists starting with "-" are values here.
_NEGATIVE_VALUES = re.compile(r"^-[\d.]+([eE][-+]?\d+)?(,[-+]?[\d.]+([eE][-+]?\d+)?)*$")


def allow_negative_lists(parser: argparse.ArgumentParser) -> None:
    """Let ``--pitch-range -90,90`` through (argparse would read ``-90,90`` as an option)."""
    parser._negative_number_matcher = _NEGATIVE_VALUES  # argparse has no public switch for this


def numbers(text: str, n: int, key: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(f"expected {n} comma-separated numbers", key=key, value=text) from None
    if len(values) != n:
        raise ConfigError(f"expected {n} comma-separated numbers", key=key, value=text)
    return values


def add_profile_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sliding-rail", action="store_true",
                        help="the sliding-rail chassis (base height 0.163 m instead of 0.103 m)")


def profile_from(args: argparse.Namespace) -> RobotProfile:
    return load_profile(sliding_rail=bool(getattr(args, "sliding_rail", False)))
