"""``servo_offsets.yaml``: the servo deviations the bus adds to every command (armsight calibrate servos).

Keys: ``deviation``, a mapping servo id -> whole pulses (0.24 degrees each, the unit of the vendor's servo
deviation values): the pulse sent to servo ``i`` is the commanded one plus ``deviation[i]``, and a position
read back has it subtracted, so apps keep speaking nominal pulses. ``estimate`` (the fitted zero offsets,
fractional pulses) and ``residuals`` are kept for the record and not used.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from armsight.config.yaml_io import read_yaml, require, write_yaml
from armsight.errors import ConfigError

FILE_NAME = "servo_offsets.yaml"
# The vendor's bus servos keep a deviation within +-125 of these units; more is a calibration gone wrong.
MAX_DEVIATION = 125


def read_servo_offsets(path: str | Path) -> dict[int, int]:
    """The deviation per servo id from a servo_offsets.yaml."""
    file = str(path)
    doc = read_yaml(path)
    dev = require(doc, "deviation", file)
    if not isinstance(dev, dict):
        raise ConfigError("expected a mapping servo id -> pulses", file=file, key="deviation", value=dev)
    out: dict[int, int] = {}
    for k, v in dev.items():
        try:
            sid = int(k)
        except (TypeError, ValueError):
            raise ConfigError("servo ids are whole numbers", file=file, key=f"deviation.{k}", value=k) from None
        if isinstance(v, bool) or not isinstance(v, int) or abs(v) > MAX_DEVIATION:
            raise ConfigError(f"a deviation is a whole number of pulses within +-{MAX_DEVIATION}", file=file,
                              key=f"deviation.{k}", value=v)
        out[sid] = v
    return out


def write_servo_offsets(path: str | Path, deviation: dict[int, int], extra: dict[str, Any] | None = None) -> Path:
    doc: dict[str, Any] = {"deviation": {int(k): int(v) for k, v in sorted(deviation.items())}}
    doc.update(extra or {})
    return write_yaml(path, doc, header="armsight calibrate servos: pulses added to every command per servo id\n"
                                        "(the vendor's deviation unit, 0.24 deg); read-backs have them subtracted")
