"""scene.json: the ground truth of a simulated scene, as ``armsight sim snapshot`` writes it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np


def _r(x: Any) -> Any:
    # Rounded to well below a micrometre so the file reads easily and repeats byte for byte.
    return np.round(np.asarray(x, dtype=float), 9).tolist()


def scene_dict(cell) -> dict[str, Any]:
    gt = cell.ground_truth()
    info = cell.camera_info
    out: dict[str, Any] = {
        "seed": cell.scenario.seed,
        "time": round(gt.time, 9),
        "blocks": [{"name": b.name, "label": b.label, "position": _r(b.position), "yaw_deg": round(b.yaw_deg, 6),
                    "size": b.size} for b in gt.blocks],
        "camera": {"K": _r(gt.K), "T_world_cam": _r(gt.T_world_cam), "D": _r(gt.D if gt.D is not None else info.D),
                   "width": info.width, "height": info.height},
        "pulses": cell.bus.read_positions([*cell.profile.arm_servo_ids, cell.profile.gripper.servo_id]),
        "calibration_tag": bool(cell.scenario.calibration_tag),
    }
    out["pulses"] = {str(k): v for k, v in out["pulses"].items()}
    errors = getattr(cell, "errors", None)
    if errors is not None and not errors.nominal:
        out["realism"] = errors.as_dict()
    if gt.target is not None:
        out["target"] = {"label": gt.target.label, "position": _r(gt.target.position),
                         "yaw_deg": round(gt.target.yaw_deg, 6)}
    return out


def write_scene(path: Path, cell) -> dict[str, Any]:
    d = scene_dict(cell)
    Path(path).write_text(json.dumps(d, indent=2) + "\n")
    return d
