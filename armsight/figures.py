"""How the bench and eval commands print their figures: one JSON object on one line (``--json``), or one
figure a line for a person to read. Outside the layers (like :mod:`armsight.errors`): any command may print
with it."""

from __future__ import annotations

import json
from typing import Any


def print_figures(figures: dict[str, Any], as_json: bool, width: int | None = None) -> None:
    """``figures`` as JSON, or ``key: value`` lines (``width`` given: the keys padded to that many columns
    instead of the colon)."""
    if as_json:
        print(json.dumps(figures))
        return
    for k, v in figures.items():
        print(f"{k:{width}s} {v}" if width is not None else f"{k}: {v}")
