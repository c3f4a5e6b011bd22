"""Reading and writing the YAML config files, with errors that name the file and the key.

Shared by the config readers: :func:`read_yaml` (a mapping or a :class:`ConfigError`), the value checks
(:func:`require`, :func:`number_list`, :func:`matrix`, :func:`rotation`) and :func:`dump_yaml`, which writes
lists of numbers in flow style (``[0.0, 1.0, 0.0]``), one matrix row per line, floats at full precision so
a file read and written back holds the same numbers.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from armsight.errors import ConfigError
from armsight.geometry.transforms import is_rotation
from armsight.validate import warn

ROTATION_TOL = 1e-3


def decode_text(data: bytes, file: str) -> str:
    """A config file's text: UTF-8 (a BOM is dropped); else GB18030 (which holds GBK and GB2312: the
    vendor's own files and Chinese users' comments) with a warning; a binary file is refused with the
    first byte that is not UTF-8."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        offset = exc.start
    if b"\x00" not in data:
        try:
            text = data.decode("gb18030")
        except UnicodeDecodeError:
            text = None
        if text is not None and not any(ord(c) < 32 and c not in "\t\n\r" for c in text):
            warn(f"{file}: not UTF-8 (byte {offset}); read as GBK/GB18030. Save it as UTF-8 to silence this")
            return text
    raise ConfigError(f"not a text file: byte {offset} is not UTF-8 (is it an image or another binary file?)",
                      file=file)


def read_yaml(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read: {exc.strerror}", file=str(p)) from None
    text = decode_text(data, str(p))
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        what = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"not valid YAML{where}: {what}", file=str(p)) from None
    if not isinstance(doc, dict):
        raise ConfigError("expected a mapping at the top level", file=str(p), value=type(doc).__name__)
    return doc


def require(doc: dict[str, Any], key: str, file: str, prefix: str = "") -> Any:
    if not isinstance(doc, dict) or key not in doc:
        raise ConfigError("missing key", file=file, key=prefix + key)
    return doc[key]


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and bool(np.isfinite(x))


def number_list(value: Any, n: int | None, file: str, key: str) -> np.ndarray:
    """A flat list of finite numbers (of length ``n`` when given)."""
    if not isinstance(value, list | tuple) or not all(_is_number(x) for x in value) or \
            (n is not None and len(value) != n):
        what = f"a list of {n} numbers" if n is not None else "a list of numbers"
        raise ConfigError(f"expected {what}", file=file, key=key, value=value)
    return np.array(value, dtype=float)


def matrix(value: Any, shape: tuple[int | None, int], file: str, key: str) -> np.ndarray:
    """A list of rows of finite numbers with the given shape (None rows: any number of rows). A flat list
    of rows*cols numbers is accepted too (ROS writes matrices flat)."""
    rows, cols = shape
    if isinstance(value, list | tuple) and value and all(_is_number(x) for x in value) and \
            rows is not None and len(value) == rows * cols:
        return np.array(value, dtype=float).reshape(rows, cols)
    ok = isinstance(value, list | tuple) and (rows is None or len(value) == rows) and len(value) > 0 and all(
        isinstance(r, list | tuple) and len(r) == cols and all(_is_number(x) for x in r) for r in value)
    if not ok:
        want = f"{rows if rows is not None else 'N'}x{cols}"
        raise ConfigError(f"expected a {want} matrix of numbers (a list of rows)", file=file, key=key, value=value)
    return np.array(value, dtype=float)


def rotation(R: np.ndarray, file: str, key: str) -> np.ndarray:
    if not is_rotation(R, tol=ROTATION_TOL):
        raise ConfigError("not a rotation matrix (R^T R must be I and det R = +1)", file=file, key=key,
                          value=np.round(R, 6).tolist())
    return R


def homogeneous(value: Any, file: str, key: str) -> np.ndarray:
    """A 4x4 rigid transform: rotation block, last row [0, 0, 0, 1]."""
    T = matrix(value, (4, 4), file, key)
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
        raise ConfigError("last row of a 4x4 transform must be [0, 0, 0, 1]", file=file, key=key,
                          value=T[3].tolist())
    rotation(T[:3, :3], file, key)
    return T


def to_plain(x: Any) -> Any:
    """numpy arrays and scalars -> lists and Python floats/ints, recursively (what YAML can write)."""
    if isinstance(x, np.ndarray):
        return to_plain(x.tolist())
    if isinstance(x, dict):
        return {k: to_plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [to_plain(v) for v in x]
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.integer | np.bool_):
        return x.item()
    return x


class _FlowRowsDumper(yaml.SafeDumper):
    """Lists of scalars in flow style, so a matrix is written one row per line."""


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(not isinstance(x, list | dict) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_FlowRowsDumper.add_representer(list, _represent_list)


def dump_yaml(doc: dict[str, Any]) -> str:
    return yaml.dump(to_plain(doc), Dumper=_FlowRowsDumper, sort_keys=False, default_flow_style=False)


def write_yaml(path: str | Path, doc: dict[str, Any], header: str | None = None) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    text = dump_yaml(doc)
    if header:
        text = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines()) + text
    p.write_text(text)
    return p
