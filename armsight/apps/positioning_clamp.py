"""positioning_clamp: wait until a block of --color has stayed put for --stable-frames frames, then pick it up
and set it down on its place position (colour sorting's recipe, for one block)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from armsight.apps import color_sorting
from armsight.apps.base import AppSpec
from armsight.apps.color_sorting import HEARTBEAT_TIMEOUT, ColorSorting, parse_targets
from armsight.apps.flags import derived, flag


@dataclass(frozen=True)
class Settings(color_sorting.Settings):
    """Colour sorting's settings for one block of one label, at its usual place position."""

    targets: tuple[str, ...] = flag(("red",), "the block to pick: red, green, blue or tag1..tag3 (default red)",
                                    name="--color", parse=lambda text: parse_targets(text, "--color"))
    place: dict[str, tuple[float, float, float]] = derived(default_factory=dict)
    heartbeat_timeout: float = derived(HEARTBEAT_TIMEOUT)
    idle_timeout: float = derived(3.0)
    max_blocks: int | None = derived(1)


class PositioningClamp(ColorSorting):
    node_name = "positioning_clamp"

    def summary(self) -> dict[str, Any]:
        return {**super().summary(), "app": "positioning_clamp"}


SPEC = AppSpec(name="positioning_clamp", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: PositioningClamp(g, ctx, s), settings_type=Settings,
               default_duration=15.0)
