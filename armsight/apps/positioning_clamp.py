"""positioning_clamp: wait until a block of --color has stayed put for --stable-frames frames, then pick it up
and set it down on its place position (colour sorting's recipe, for one block)."""

from __future__ import annotations

import argparse
from typing import Any

from armsight.apps.base import AppSpec
from armsight.apps.color_sorting import (
    PLACE_POSITIONS,
    STABLE_FRAMES,
    ColorSorting,
    Settings,
    check_places_reachable,
    parse_targets,
)
from armsight.apps.table_view import add_table_arguments, table_config
from armsight.errors import ConfigError


def add_arguments(parser: Any) -> None:
    parser.add_argument("--color", default="red", help="the block to pick: red, green, blue or tag1..tag3")
    parser.add_argument("--stable-frames", type=int, default=STABLE_FRAMES,
                        help="frames the block must stay within 5 mm before the arm moves")
    add_table_arguments(parser)


def settings(args: argparse.Namespace) -> Settings:
    targets = parse_targets(args.color)
    if args.stable_frames < 1:
        raise ConfigError("must be at least 1", key="--stable-frames", value=args.stable_frames)
    table = table_config(args)
    if targets[0] in table.lab:
        table.lab.get(targets[0])
    check_places_reachable(PLACE_POSITIONS, targets)
    return Settings(targets=targets, places=dict(PLACE_POSITIONS), table=table, stable_frames=args.stable_frames,
                    idle_timeout=3.0, max_blocks=1)


class PositioningClamp(ColorSorting):
    node_name = "positioning_clamp"
    def summary(self) -> dict[str, Any]:
        return {**super().summary(), "app": "positioning_clamp"}


SPEC = AppSpec(name="positioning_clamp", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: PositioningClamp(g, ctx, s), add_arguments=add_arguments,
               settings=settings, default_duration=15.0)
