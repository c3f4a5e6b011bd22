"""``--config-dir``: which of its files a run uses, which come from the package's defaults, and what is
refused. A folder with none of the known files is refused (it would silently run on the defaults); a
near-miss name (``lab_config.yml``, ``Transform.yaml``) is named in a warning, or in the error."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from armsight.errors import ConfigError

# The files a --config-dir may hold; the package ships a default of each in armsight/config/defaults/.
KNOWN_FILES = ("lab_config.yaml", "transform.yaml", "calibration.yaml", "catalogue.yaml", "camera_info.yaml")
DEFAULTS_DIR = Path(__file__).parent / "defaults"


@dataclass(frozen=True)
class ConfigDirFiles:
    folder: Path
    used: dict[str, Path] = field(default_factory=dict)  # known name -> the folder's file
    defaults: tuple[str, ...] = ()  # known names the package's defaults stand in for
    near_misses: dict[str, str] = field(default_factory=dict)  # the folder's file -> the name it resembles

    def lines(self) -> list[str]:
        out = [f"config: {name} from {path}" for name, path in self.used.items()]
        if self.defaults:
            out.append(f"config: package defaults for {', '.join(self.defaults)}")
        return out

    def warnings(self) -> list[str]:
        return [f"{self.folder / got}: ignored; did you mean {want}?" for got, want in self.near_misses.items()]


def _near_miss(name: str) -> str | None:
    stem, _, ext = name.lower().rpartition(".")
    if not stem:
        return None
    for known in KNOWN_FILES:
        k_stem = known[: -len(".yaml")]
        if name != known and stem.replace("-", "_") == k_stem and ext in ("yml", "yaml", "yaml~", "txt", "json"):
            return known
    return None


def config_dir_files(folder: Path | str) -> ConfigDirFiles:
    """What ``folder`` gives a run; a ConfigError when it is not a folder or holds none of the known files."""
    folder = Path(folder)
    if not folder.is_dir():
        what = "is a file, not a folder" if folder.exists() else "no such folder"
        raise ConfigError(what, key="--config-dir", value=str(folder))
    used = {name: folder / name for name in KNOWN_FILES if (folder / name).is_file()}
    near = {}
    for p in sorted(folder.iterdir()):
        want = _near_miss(p.name) if p.is_file() else None
        if want is not None:
            near[p.name] = want
    if not used:
        hint = "; ".join(f"{got}: did you mean {want}?" for got, want in near.items())
        raise ConfigError(f"holds none of {', '.join(KNOWN_FILES)}" + (f" ({hint})" if hint else ""),
                          key="--config-dir", value=str(folder))
    defaults = tuple(n for n in KNOWN_FILES if n not in used)
    return ConfigDirFiles(folder, used, defaults, near)
