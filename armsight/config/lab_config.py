"""LAB colour thresholds in the vendor's ``lab_config.yaml`` format, read and written unchanged.

The file (``shared/jetarm.md``)::

    /**:
      ros__parameters:
        color_range_list:
          red:
            min: [9, 146, 146]
            max: [160, 187, 207]

Values are OpenCV's 8-bit LAB (L, a, b each 0..255). Keys we do not use (other parameters beside
``color_range_list``) are kept as they were and written back.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from armsight.config.yaml_io import dump_yaml, read_yaml
from armsight.errors import ConfigError

ROOT_KEY = "/**"
PARAMS_KEY = "ros__parameters"
RANGES_KEY = "color_range_list"


def default_lab_config_path() -> Path:
    """The shipped file, carrying the vendor's default thresholds."""
    return Path(str(resources.files("armsight.config").joinpath("defaults/lab_config.yaml")))


@dataclass(frozen=True)
class LabRange:
    """One colour's inclusive LAB box: ``lower <= (L, a, b) <= upper`` per channel, 8-bit values."""

    name: str
    lower: tuple[int, int, int]
    upper: tuple[int, int, int]

    def __post_init__(self) -> None:
        for which, v in (("min", self.lower), ("max", self.upper)):
            if len(v) != 3 or not all(isinstance(x, int) and 0 <= x <= 255 for x in v):
                raise ConfigError("LAB bound must be three integers in 0..255", key=f"{self.name}.{which}",
                                  value=list(v))
        if any(lo > hi for lo, hi in zip(self.lower, self.upper, strict=True)):
            raise ConfigError("min exceeds max on some channel", key=self.name,
                              value={"min": list(self.lower), "max": list(self.upper)})

    @property
    def lower_array(self) -> np.ndarray:
        """(3,) uint8, the form cv2.inRange takes."""
        return np.array(self.lower, dtype=np.uint8)

    @property
    def upper_array(self) -> np.ndarray:
        return np.array(self.upper, dtype=np.uint8)

    def contains(self, lab: np.ndarray) -> np.ndarray:
        """Boolean mask of LAB pixels (..., 3) inside the box."""
        lab = np.asarray(lab)
        return np.all((lab >= self.lower_array) & (lab <= self.upper_array), axis=-1)


@dataclass
class LabConfig:
    """All colours of a file, in file order, plus whatever else the file carried (kept for writing)."""

    ranges: dict[str, LabRange]
    source: str | None = None
    _document: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def names(self) -> list[str]:
        return list(self.ranges)

    def __getitem__(self, name: str) -> LabRange:
        return self.get(name)

    def __contains__(self, name: object) -> bool:
        return name in self.ranges

    def get(self, name: str) -> LabRange:
        try:
            return self.ranges[name]
        except KeyError:
            raise ConfigError(f"unknown colour; known colours: {', '.join(self.ranges)}",
                              file=self.source, key=f"{RANGES_KEY}.{name}", value=name) from None

    def select(self, names: list[str] | tuple[str, ...]) -> list[LabRange]:
        return [self.get(n) for n in names]

    def with_range(self, r: LabRange) -> LabConfig:
        """A copy with one colour added or replaced (what the threshold-tuning app saves)."""
        ranges = dict(self.ranges)
        ranges[r.name] = r
        return LabConfig(ranges=ranges, source=self.source, _document=copy.deepcopy(self._document))

    def to_document(self) -> dict[str, Any]:
        doc = copy.deepcopy(self._document) or {ROOT_KEY: {PARAMS_KEY: {}}}
        params = doc.setdefault(ROOT_KEY, {}).setdefault(PARAMS_KEY, {})
        params[RANGES_KEY] = {n: {"min": list(r.lower), "max": list(r.upper)} for n, r in self.ranges.items()}
        return doc


def _bound(value: Any, file: str, key: str) -> tuple[int, int, int]:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ConfigError("expected a list of three integers [L, a, b]", file=file, key=key, value=value)
    out = []
    for x in value:
        # bool is an int in Python; a threshold of `true` is a typo, not a value.
        if isinstance(x, bool) or not isinstance(x, int | float) or float(x) != int(x) or not 0 <= x <= 255:
            raise ConfigError("LAB values must be integers in 0..255", file=file, key=key, value=value)
        out.append(int(x))
    return out[0], out[1], out[2]


def parse_lab_config(doc: Any, source: str = "<lab_config>") -> LabConfig:
    """Validate a loaded YAML document; every error names the file and the key path."""
    if not isinstance(doc, dict) or ROOT_KEY not in doc:
        raise ConfigError(f"missing top-level key '{ROOT_KEY}'", file=source, key=ROOT_KEY)
    params = doc[ROOT_KEY]
    if not isinstance(params, dict) or not isinstance(params.get(PARAMS_KEY), dict):
        raise ConfigError(f"missing '{PARAMS_KEY}' mapping", file=source, key=f"{ROOT_KEY}.{PARAMS_KEY}")
    lst = params[PARAMS_KEY].get(RANGES_KEY)
    base = f"{ROOT_KEY}.{PARAMS_KEY}.{RANGES_KEY}"
    if not isinstance(lst, dict) or not lst:
        raise ConfigError("missing or empty colour mapping", file=source, key=base, value=lst)
    ranges: dict[str, LabRange] = {}
    for name, entry in lst.items():
        key = f"{base}.{name}"
        if not isinstance(entry, dict):
            raise ConfigError("expected a mapping with 'min' and 'max'", file=source, key=key, value=entry)
        for k in ("min", "max"):
            if k not in entry:
                raise ConfigError(f"missing '{k}'", file=source, key=f"{key}.{k}")
        lo = _bound(entry["min"], source, f"{key}.min")
        hi = _bound(entry["max"], source, f"{key}.max")
        bad = [c for c, (a, b) in zip("Lab", zip(lo, hi, strict=True), strict=True) if a > b]
        if bad:  # said once, with both bounds
            raise ConfigError(f"min exceeds max on channel {', '.join(bad)}", file=source, key=key,
                              value={"min": list(lo), "max": list(hi)})
        try:
            ranges[str(name)] = LabRange(str(name), lo, hi)
        except ConfigError as exc:
            raise ConfigError(str(exc), file=source, key=key, value={"min": list(lo), "max": list(hi)}) from None
    return LabConfig(ranges=ranges, source=source, _document=copy.deepcopy(doc))


def load_lab_config(path: str | Path | None = None) -> LabConfig:
    """Read a ``lab_config.yaml`` (the shipped vendor defaults when ``path`` is None)."""
    p = Path(path) if path is not None else default_lab_config_path()
    return parse_lab_config(read_yaml(p), str(p))


def dump_lab_config(cfg: LabConfig) -> str:
    """The file's text: lists of scalars in flow style (``[9, 146, 146]``), as the vendor writes them."""
    return dump_yaml(cfg.to_document())


def save_lab_config(cfg: LabConfig, path: str | Path) -> None:
    Path(path).write_text(dump_lab_config(cfg))
