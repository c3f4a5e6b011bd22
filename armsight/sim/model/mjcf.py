"""What every model builder shares: a part of the scene (its share of each MJCF section), number formatting and
the rotations MJCF wants (mujoco-free, so building a model never imports mujoco)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class ModelPart:
    """One builder's share of the scene: its lines for each section of the MJCF, in that section's order.

    The scene puts the parts' lines one part after the other, so a part's bodies, joints and actuators keep
    their relative order; ``key_qpos`` and ``key_act`` are the part's joints and actuator states at home, in the
    order its joints and actuators appear.
    """

    name: str
    defaults: list[str] = field(default_factory=list)  # <default class="..."> elements
    assets: list[str] = field(default_factory=list)  # <texture>, <material>
    files: dict[str, bytes] = field(default_factory=dict)  # asset files the assets name, by file name
    visual: list[str] = field(default_factory=list)  # children of <visual> (each element at most once in all)
    worldbody: list[str] = field(default_factory=list)
    contact: list[str] = field(default_factory=list)
    actuators: list[str] = field(default_factory=list)
    key_qpos: list[float] = field(default_factory=list)
    key_act: list[float] = field(default_factory=list)
    offscreen: tuple[int, int] = (0, 0)  # the largest offscreen render (width, height) a camera of the part needs


def fmt(values: Any) -> str:
    """Numbers as MJCF wants them: space-separated, 9 significant digits (a float32 survives the round trip)."""
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def quat_from_R(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix, Shepperd's method."""
    m = np.asarray(R, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [s / 4, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4]
    q = np.array(q)
    return q / np.linalg.norm(q)


def yaw_quat(yaw_deg: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a turn about world z."""
    h = math.radians(yaw_deg) / 2
    return (math.cos(h), 0.0, 0.0, math.sin(h))


def look_at_xyaxes(pos: Any, target: Any) -> str:
    """A camera's ``xyaxes`` so that it looks from ``pos`` at ``target`` with world z up in its image."""
    f = np.asarray(target, float) - np.asarray(pos, float)
    f /= np.linalg.norm(f)
    x = np.cross(f, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(x, f)
    return fmt(np.concatenate([x, y]))


def lines(items: list[str], indent: int) -> str:
    """Section lines, one a line at this indent (empty lines dropped)."""
    pad = " " * indent
    return "\n".join(pad + s.strip() for s in items if s.strip())
