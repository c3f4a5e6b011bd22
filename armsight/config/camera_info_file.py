"""ROS camera_info YAML, as ``camera_calibration`` (and ``camera_calibration_parsers``) writes it::

    image_width: 640
    image_height: 480
    camera_name: depth_cam
    camera_matrix: {rows: 3, cols: 3, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}
    distortion_model: plumb_bob
    distortion_coefficients: {rows: 1, cols: 5, data: [k1, k2, p1, p2, k3]}
    rectification_matrix: {rows: 3, cols: 3, data: [...]}
    projection_matrix: {rows: 3, cols: 4, data: [...]}

(each matrix written as a block mapping). It reads into the core's one camera type,
:class:`armsight.geometry.camera_model.CameraModel`, and is written back with the same content.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from armsight.config.yaml_io import number_list, read_yaml, require, write_yaml
from armsight.errors import ConfigError
from armsight.geometry.camera_model import CameraModel

DISTORTION_MODELS = {"plumb_bob": (4, 5), "rational_polynomial": (8,)}


def default_camera_info_path() -> Path:
    """The simulated wrist camera: 640x480, fx = fy = 450, cx = 320, cy = 240, no distortion."""
    return Path(str(resources.files("armsight.config").joinpath("defaults/camera_info.yaml")))


@dataclass
class CameraInfoFile:
    """Everything the file holds: the camera we use plus the name, R and P (kept for writing)."""

    info: CameraModel
    camera_name: str = "depth_cam"
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    P: np.ndarray | None = None  # 3x4; None: [K | 0], what a monocular calibration writes
    source: str | None = None

    @property
    def projection(self) -> np.ndarray:
        if self.P is not None:
            return self.P
        return np.hstack([self.info.K, np.zeros((3, 1))])

    def to_document(self) -> dict[str, Any]:
        def mat(a: np.ndarray) -> dict[str, Any]:
            a = np.atleast_2d(np.asarray(a, dtype=float))
            return {"rows": int(a.shape[0]), "cols": int(a.shape[1]), "data": a.reshape(-1).tolist()}

        return {
            "image_width": int(self.info.width),
            "image_height": int(self.info.height),
            "camera_name": self.camera_name,
            "camera_matrix": mat(self.info.K),
            "distortion_model": self.info.distortion_model,
            # a camera without a lens model is written as plumb bob with zero coefficients
            "distortion_coefficients": mat((self.info.D if len(self.info.D) else np.zeros(5)).reshape(1, -1)),
            "rectification_matrix": mat(self.R),
            "projection_matrix": mat(self.projection),
        }


def _ros_matrix(doc: dict[str, Any], key: str, shape: tuple[int, int] | None, file: str) -> np.ndarray:
    entry = require(doc, key, file)
    if not isinstance(entry, dict):
        raise ConfigError("expected a mapping with rows, cols and data", file=file, key=key, value=entry)
    rows = require(entry, "rows", file, f"{key}.")
    cols = require(entry, "cols", file, f"{key}.")
    if not isinstance(rows, int) or not isinstance(cols, int) or rows < 1 or cols < 0:
        raise ConfigError("rows and cols must be positive integers", file=file, key=key, value=(rows, cols))
    if shape is not None and (rows, cols) != shape:
        raise ConfigError(f"expected a {shape[0]}x{shape[1]} matrix", file=file, key=key, value=(rows, cols))
    data = number_list(require(entry, "data", file, f"{key}."), rows * cols, file, f"{key}.data")
    return data.reshape(rows, cols)


def parse_camera_info(doc: dict[str, Any], source: str = "<camera_info>") -> CameraInfoFile:
    width = require(doc, "image_width", source)
    height = require(doc, "image_height", source)
    for k, v in (("image_width", width), ("image_height", height)):
        if not isinstance(v, int) or isinstance(v, bool) or v <= 0:
            raise ConfigError("expected a positive integer", file=source, key=k, value=v)
    K = _ros_matrix(doc, "camera_matrix", (3, 3), source)
    if not (K[0, 0] > 0 and K[1, 1] > 0) or not np.allclose(K[2], [0, 0, 1]) or K[1, 0] != 0:
        raise ConfigError("camera_matrix must be [fx, 0, cx, 0, fy, cy, 0, 0, 1] with fx, fy > 0",
                          file=source, key="camera_matrix", value=K.reshape(-1).tolist())
    model = doc.get("distortion_model", "plumb_bob")
    if model not in DISTORTION_MODELS:
        raise ConfigError(f"unsupported distortion model; use one of {', '.join(DISTORTION_MODELS)}",
                          file=source, key="distortion_model", value=model)
    D = _ros_matrix(doc, "distortion_coefficients", None, source).reshape(-1)
    if len(D) not in DISTORTION_MODELS[model]:
        raise ConfigError(f"{model} takes {' or '.join(map(str, DISTORTION_MODELS[model]))} coefficients",
                          file=source, key="distortion_coefficients", value=D.tolist())
    R = _ros_matrix(doc, "rectification_matrix", (3, 3), source) if "rectification_matrix" in doc else np.eye(3)
    P = _ros_matrix(doc, "projection_matrix", (3, 4), source) if "projection_matrix" in doc else None
    name = doc.get("camera_name", "depth_cam")
    info = CameraModel(K=K, D=D, width=width, height=height)
    return CameraInfoFile(info=info, camera_name=str(name), R=R, P=P, source=source)


def read_camera_info_file(path: str | Path | None = None) -> CameraInfoFile:
    """Read a camera_info YAML (the simulated camera's when ``path`` is None)."""
    p = Path(path) if path is not None else default_camera_info_path()
    return parse_camera_info(read_yaml(p), str(p))


def load_camera_info(path: str | Path | None = None) -> CameraModel:
    """The camera a camera_info YAML describes (the simulated camera's when ``path`` is None)."""
    return read_camera_info_file(path).info


def write_camera_info_file(path: str | Path, data: CameraInfoFile | CameraModel, camera_name: str = "depth_cam",
                           header: str | None = None) -> Path:
    if isinstance(data, CameraModel):
        data = CameraInfoFile(info=data, camera_name=camera_name)
    return write_yaml(path, data.to_document(), header=header)
