"""The named robot profiles: one YAML file per arm in ``armsight/robot/profiles/``, read once.

A profile file states every field of :class:`RobotProfile`; a variant names its base with ``extends: NAME``
and states only what differs (mappings merge key by key, anything else replaces). Unknown keys, missing keys
and values of the wrong type are refused with the file, the key and the value.
"""

from __future__ import annotations

import dataclasses
import typing
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from armsight.errors import ConfigError
from armsight.robot.profile import GripperSpec, JointSpec, Links, NamedPoses, RobotProfile

DEFAULT_PROFILE = "jetarm"
_EXTENDS = "extends"


def _profiles_dir() -> Path:
    return Path(str(resources.files("armsight.robot").joinpath("profiles")))


def profile_names() -> list[str]:
    """Every shipped profile, sorted."""
    return sorted(p.stem for p in _profiles_dir().glob("*.yaml"))


def get_profile(name: str) -> RobotProfile:
    """The profile called ``name``; an unknown name is refused with the list of known ones."""
    if name not in profile_names():
        raise ConfigError(f"unknown robot profile; known profiles: {', '.join(profile_names())}",
                          key="--profile", value=name)
    return _load(name)


@cache
def _load(name: str) -> RobotProfile:
    doc, file = _merged_document(name, ())
    return parse_profile(doc, file)


def _read(name: str) -> tuple[dict[str, Any], str]:
    path = _profiles_dir() / f"{name}.yaml"
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"not valid YAML: {exc}".splitlines()[0], file=str(path)) from None
    if not isinstance(doc, dict):
        raise ConfigError("expected a mapping", file=str(path), value=doc)
    return doc, str(path)


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _merged_document(name: str, seen: tuple[str, ...]) -> tuple[dict[str, Any], str]:
    doc, file = _read(name)
    base = doc.pop(_EXTENDS, None)
    if base is None:
        return doc, file
    if not isinstance(base, str) or base not in profile_names():
        raise ConfigError(f"extends an unknown profile; known profiles: {', '.join(profile_names())}",
                          file=file, key=_EXTENDS, value=base)
    if base in seen or base == name:
        raise ConfigError("profiles extend each other in a circle", file=file, key=_EXTENDS, value=base)
    base_doc, _ = _merged_document(base, (*seen, name))
    return _merge(base_doc, doc), file


def _scalar(value: Any, kind: type, file: str, key: str) -> Any:
    # bool is an int in Python; `true` where a number belongs is a typo.
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError("expected a string", file=file, key=key, value=value)
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError("expected a number", file=file, key=key, value=value)
    if kind is int:
        if float(value) != int(value):
            raise ConfigError("expected an integer", file=file, key=key, value=value)
        return int(value)
    return float(value)


def _value(value: Any, hint: Any, file: str, key: str) -> Any:
    if typing.get_origin(hint) is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list):
            raise ConfigError("expected a list", file=file, key=key, value=value)
        kinds = [args[0]] * len(value) if len(args) == 2 and args[1] is Ellipsis else list(args)
        if len(kinds) != len(value):
            raise ConfigError(f"expected a list of {len(kinds)}", file=file, key=key, value=value)
        return tuple(_scalar(v, k, file, f"{key}[{i}]") for i, (v, k) in enumerate(zip(value, kinds, strict=True)))
    return _scalar(value, hint, file, key)


def _fields(doc: Any, cls: type, file: str, key: str, special: dict[str, Any] | None = None) -> Any:
    """``cls`` from a mapping holding exactly its fields (``special`` supplies already-parsed ones)."""
    if not isinstance(doc, dict):
        raise ConfigError("expected a mapping", file=file, key=key or None, value=doc)
    special = special or {}
    names = [f.name for f in dataclasses.fields(cls)]
    prefix = f"{key}." if key else ""
    unknown = [k for k in doc if k not in names]
    if unknown:
        raise ConfigError(f"unknown key; expected {', '.join(names)}", file=file, key=f"{prefix}{unknown[0]}",
                          value=doc[unknown[0]])
    missing = [n for n in names if n not in doc]
    if missing:
        raise ConfigError("missing key", file=file, key=f"{prefix}{missing[0]}")
    hints = typing.get_type_hints(cls)
    values = {n: special[n] if n in special else _value(doc[n], hints[n], file, f"{prefix}{n}") for n in names}
    return cls(**values)


def _transform(value: Any, file: str, key: str) -> np.ndarray:
    try:
        T = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("expected a 4x4 matrix of numbers", file=file, key=key, value=value) from None
    if T.shape != (4, 4) or not np.allclose(T[3], [0, 0, 0, 1]):
        raise ConfigError("expected a 4x4 homogeneous matrix", file=file, key=key, value=value)
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) <= 0:
        raise ConfigError("the rotation part is not a rotation", file=file, key=key, value=value)
    return T


def parse_profile(doc: dict[str, Any], file: str) -> RobotProfile:
    """Validate one merged profile document into a :class:`RobotProfile`."""
    joints_doc = doc.get("joints")
    if not isinstance(joints_doc, list) or not joints_doc:
        raise ConfigError("expected a list of joints", file=file, key="joints", value=joints_doc)
    joints = tuple(_fields(j, JointSpec, file, f"joints[{i}]") for i, j in enumerate(joints_doc))
    for i, j in enumerate(joints):
        if j.sign not in (1.0, -1.0):
            raise ConfigError("sign must be 1 or -1", file=file, key=f"joints[{i}].sign", value=j.sign)
        if j.deg_per_pulse <= 0 or not j.pulse_min <= j.pulse_centre <= j.pulse_max:
            raise ConfigError("the pulse map needs deg_per_pulse > 0 and pulse_min <= pulse_centre <= pulse_max",
                              file=file, key=f"joints[{i}]", value=dataclasses.asdict(j))
        if j.lower_deg >= j.upper_deg:
            raise ConfigError("lower_deg must be below upper_deg", file=file, key=f"joints[{i}]",
                              value=[j.lower_deg, j.upper_deg])
    ids = [j.servo_id for j in joints]
    special = {
        "joints": joints,
        "gripper": _fields(doc.get("gripper"), GripperSpec, file, "gripper"),
        "links": _fields(doc.get("links"), Links, file, "links"),
        "poses": _fields(doc.get("poses"), NamedPoses, file, "poses"),
        "T_tool_cam": _transform(doc.get("T_tool_cam"), file, "T_tool_cam"),
    }
    if special["gripper"].servo_id in ids or len(set(ids)) != len(ids):
        raise ConfigError("servo ids must be distinct", file=file, key="gripper.servo_id",
                          value=[*ids, special["gripper"].servo_id])
    profile = _fields(doc, RobotProfile, file, "", special)
    for pose in ("observation", "home"):
        pulses = getattr(profile.poses, pose)
        if len(pulses) != len(joints) or not all(j.pulse_in_range(p) for j, p in zip(joints, pulses, strict=False)):
            raise ConfigError(f"expected {len(joints)} pulses inside each joint's pulse range", file=file,
                              key=f"poses.{pose}", value=list(pulses))
    return profile
