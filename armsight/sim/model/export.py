"""A scene's MJCF written to a folder (``scene.xml`` and the texture files it names, by relative path), so that
MuJoCo's own viewer opens it: ``python -m mujoco.viewer --mjcf DIR/scene.xml``."""

from __future__ import annotations

import os
from pathlib import Path

from armsight.errors import ConfigError
from armsight.robot.profile import RobotProfile
from armsight.sim.model.camera import camera_matrix
from armsight.sim.model.scene import BuiltModel, scenario_model
from armsight.sim.scenario import ScenarioConfig, layout_blocks

SCENE_FILE = "scene.xml"


def export_model(scenario: ScenarioConfig, profile: RobotProfile) -> BuiltModel:
    """The model the simulator builds for this scenario, without opening it."""
    scenario.validate()
    wide_canvas = None
    if scenario.lens_distortion:
        from armsight.sim.lens import USB_CAMERA_D, distortion_maps

        wide_canvas = distortion_maps(camera_matrix(), USB_CAMERA_D).canvas
    return scenario_model(scenario, profile, layout_blocks(scenario), wide_canvas=wide_canvas)


def _write(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def write_model(built: BuiltModel, out: Path) -> list[Path]:
    """Write the model into folder ``out`` (made if missing): the textures first, then ``scene.xml``, so a scene
    file is only there with what it names. Returns the paths written, the scene file first."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError("exists and is not a folder", key="--out", value=str(out))
    try:
        out.mkdir(parents=True, exist_ok=True)
        assets = []
        for name, data in sorted(built.assets.items()):
            _write(out / name, data)
            assets.append(out / name)
        _write(out / SCENE_FILE, built.xml.encode())
    except OSError as exc:
        raise ConfigError(f"cannot write the scene there ({exc.strerror or exc})", key="--out",
                          value=str(out)) from None
    return [out / SCENE_FILE, *assets]
