"""The workcell catalogue: every block label (colours and tags) with what the rest of armsight needs of it.

One file, ``catalogue.yaml`` (the shipped one in ``config/defaults``; a ``catalogue.yaml`` in ``--config-dir``
wins), read once. Per label: its kind (``color`` or ``tag``), the ``lab_config.yaml`` entry a colour's detector
thresholds (``lab``) or a tag's family and id, the annotation colour (``draw_bgr``), the simulated material
(``sim_rgb``), the place position colour sorting sets it on (``place``), and how many of it the default sorting
scene spawns (``scene_count``); plus the cube edge (``block_size``) shared by every block. A new colour is one
range in ``lab_config.yaml`` and one entry here, nothing else.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from armsight.config.yaml_io import read_yaml
from armsight.errors import ConfigError

CATALOGUE_FILE = "catalogue.yaml"
KINDS = ("color", "tag")
TAG_FAMILIES = ("tag36h11",)
_COMMON = ("kind", "draw_bgr", "sim_rgb", "place", "scene_count")
_BY_KIND = {"color": ("lab",), "tag": ("tag_family", "tag_id")}


def default_catalogue_path() -> Path:
    return Path(str(resources.files("armsight.config").joinpath(f"defaults/{CATALOGUE_FILE}")))


@dataclass(frozen=True)
class BlockType:
    """One label of the catalogue."""

    label: str
    kind: str  # "color" or "tag"
    draw_bgr: tuple[int, int, int]
    sim_rgb: tuple[float, float, float]
    place: tuple[float, float, float]  # block centre, world frame, metres
    scene_count: int
    lab: str | None = None  # colour: its lab_config.yaml entry
    tag_family: str | None = None  # tag: its AprilTag family and id
    tag_id: int | None = None

    @property
    def is_tag(self) -> bool:
        return self.kind == "tag"


@dataclass(frozen=True)
class Catalogue:
    block_size: float
    blocks: tuple[BlockType, ...]  # in file order
    source: str = "<catalogue>"
    # The run's lab_config (a LabConfig) once checked against it (:func:`catalogue_for`): the colours' ranges.
    lab: Any = field(default=None, compare=False, repr=False)

    def lab_range(self, label: str) -> Any:
        """The LAB range a colour label's detector uses (from the lab_config this catalogue was checked with)."""
        if self.lab is None:
            raise ConfigError("the catalogue was not checked against a lab_config", file=self.source, key=label)
        return self.lab.get(str(self[label].lab))

    def __getitem__(self, label: str) -> BlockType:
        for b in self.blocks:
            if b.label == label:
                return b
        raise ConfigError(f"unknown block label; use one of {', '.join(self.labels)}", file=self.source,
                          key="labels", value=label)

    def __contains__(self, label: object) -> bool:
        return label in self.labels

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(b.label for b in self.blocks)

    @property
    def color_labels(self) -> tuple[str, ...]:
        return tuple(b.label for b in self.blocks if not b.is_tag)

    @property
    def tag_labels(self) -> tuple[str, ...]:
        return tuple(b.label for b in self.blocks if b.is_tag)

    @property
    def place_positions(self) -> dict[str, tuple[float, float, float]]:
        return {b.label: b.place for b in self.blocks}

    @property
    def tag_ids(self) -> dict[str, int]:
        return {b.label: int(b.tag_id) for b in self.blocks if b.is_tag and b.tag_id is not None}

    @property
    def lab_entries(self) -> dict[str, str]:
        """colour label -> its lab_config.yaml entry."""
        return {b.label: str(b.lab) for b in self.blocks if not b.is_tag}

    def label_of_tag(self, tag_id: int) -> str | None:
        for b in self.blocks:
            if b.is_tag and b.tag_id == tag_id:
                return b.label
        return None

    def scene_labels(self) -> list[str]:
        """The default sorting scene's blocks: each label ``scene_count`` times, in file order."""
        return [b.label for b in self.blocks for _ in range(b.scene_count)]

    def check_lab(self, lab: Any) -> None:
        """Every colour's lab entry must be in ``lab`` (a LabConfig): refused at start, not mid-run."""
        for b in self.blocks:
            if not b.is_tag and b.lab not in lab:
                raise ConfigError(f"colour {b.label!r} names lab entry {b.lab!r}, which {lab.source or 'lab_config'}"
                                  f" does not have (it has {', '.join(lab.names)})", file=self.source,
                                  key=f"labels.{b.label}.lab", value=b.lab)


def _numbers(value: Any, n: int, kind: type, file: str, key: str, lo: float | None = None,
             hi: float | None = None) -> tuple:
    if not isinstance(value, list) or len(value) != n:
        raise ConfigError(f"expected a list of {n} numbers", file=file, key=key, value=value)
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, int | float) or (kind is int and float(v) != int(v)):
            raise ConfigError(f"expected {n} {'integers' if kind is int else 'numbers'}", file=file, key=key,
                              value=value)
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise ConfigError(f"values must lie in {lo:g}..{hi:g}", file=file, key=key, value=value)
        out.append(kind(v))
    return tuple(out)


def _block(label: str, doc: Any, file: str) -> BlockType:
    key = f"labels.{label}"
    if not isinstance(doc, dict):
        raise ConfigError("expected a mapping", file=file, key=key, value=doc)
    kind = doc.get("kind")
    if kind not in KINDS:
        raise ConfigError(f"kind must be one of {', '.join(KINDS)}", file=file, key=f"{key}.kind", value=kind)
    allowed = _COMMON + _BY_KIND[kind]
    for k in doc:
        if k not in allowed:
            raise ConfigError(f"unknown key for a {kind} block; expected {', '.join(allowed)}", file=file,
                              key=f"{key}.{k}", value=doc[k])
    for k in allowed:
        if k not in doc:
            raise ConfigError("missing key", file=file, key=f"{key}.{k}")
    count = doc["scene_count"]
    if isinstance(count, bool) or not isinstance(count, int) or count < 0:
        raise ConfigError("expected a count >= 0", file=file, key=f"{key}.scene_count", value=count)
    extra: dict[str, Any] = {}
    if kind == "color":
        if not isinstance(doc["lab"], str) or not doc["lab"]:
            raise ConfigError("expected the name of a lab_config.yaml entry", file=file, key=f"{key}.lab",
                              value=doc["lab"])
        extra["lab"] = doc["lab"]
    else:
        if doc["tag_family"] not in TAG_FAMILIES:
            raise ConfigError(f"tag_family must be one of {', '.join(TAG_FAMILIES)}", file=file,
                              key=f"{key}.tag_family", value=doc["tag_family"])
        tid = doc["tag_id"]
        if isinstance(tid, bool) or not isinstance(tid, int) or not 0 <= tid < 587:
            raise ConfigError("expected a tag36h11 id 0..586", file=file, key=f"{key}.tag_id", value=tid)
        extra.update(tag_family=doc["tag_family"], tag_id=tid)
    return BlockType(label=label, kind=kind,
                     draw_bgr=_numbers(doc["draw_bgr"], 3, int, file, f"{key}.draw_bgr", 0, 255),
                     sim_rgb=_numbers(doc["sim_rgb"], 3, float, file, f"{key}.sim_rgb", 0.0, 1.0),
                     place=_numbers(doc["place"], 3, float, file, f"{key}.place"),
                     scene_count=count, **extra)


def parse_catalogue(doc: Any, source: str = "<catalogue>") -> Catalogue:
    """Validate a loaded document; every error names the file, the key and the value."""
    if not isinstance(doc, dict):
        raise ConfigError("expected a mapping with block_size and labels", file=source, value=doc)
    for k in doc:
        if k not in ("block_size", "labels"):
            raise ConfigError("unknown key; expected block_size, labels", file=source, key=str(k), value=doc[k])
    size = doc.get("block_size")
    if isinstance(size, bool) or not isinstance(size, int | float) or not 0.005 <= size <= 0.1:
        raise ConfigError("block_size must be a cube edge of 0.005..0.1 m", file=source, key="block_size",
                          value=size)
    labels = doc.get("labels")
    if not isinstance(labels, dict) or not labels:
        raise ConfigError("expected a mapping of block labels", file=source, key="labels", value=labels)
    blocks = tuple(_block(str(label), entry, source) for label, entry in labels.items())
    ids = [b.tag_id for b in blocks if b.is_tag]
    if len(set(ids)) != len(ids):
        raise ConfigError("two tag labels share a tag id", file=source, key="labels", value=ids)
    return Catalogue(block_size=float(size), blocks=blocks, source=source)


@cache
def _load(path: str) -> Catalogue:
    return parse_catalogue(read_yaml(path), path)


def load_catalogue(path: str | Path | None = None) -> Catalogue:
    """A ``catalogue.yaml`` (the shipped one when ``path`` is None), read once per file."""
    return _load(str(Path(path) if path is not None else default_catalogue_path()))


@cache
def default_catalogue() -> Catalogue:
    """The shipped catalogue with the vendor's lab_config."""
    return catalogue_for(None)


def catalogue_for(config_dir: str | Path | None, lab: Any = None) -> Catalogue:
    """The catalogue of a run: ``config_dir/catalogue.yaml`` when there is one, else the shipped one; checked
    against ``lab`` (a LabConfig; default: ``config_dir/lab_config.yaml`` when there is one, else the vendor's)."""
    from armsight.config.lab_config import load_lab_config

    path = None
    if config_dir is not None and (Path(config_dir) / CATALOGUE_FILE).is_file():
        path = Path(config_dir) / CATALOGUE_FILE
    cat = load_catalogue(path)
    if lab is None:
        lab_path = None
        if config_dir is not None and (Path(config_dir) / "lab_config.yaml").is_file():
            lab_path = Path(config_dir) / "lab_config.yaml"
        lab = load_lab_config(lab_path)
    cat.check_lab(lab)
    return replace(cat, lab=lab)
