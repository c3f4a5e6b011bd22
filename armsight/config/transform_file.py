"""The vendor's ``transform.yaml``: the calibration tag seen from the observation pose.

Keys (``shared/jetarm.md``):

- ``extristric`` (sic): 4 rows of 3. Row 0 is the tag's translation in the camera frame (solvePnP at the
  observation pose), rows 1-3 its rotation matrix: together T_cam_tag.
- ``corners``: the white area's four corners (+-0.065, +-0.0835, 0) and, last, its centre, in the tag frame.
- ``white_area_pose_world``: 4x4, the tag frame in the world frame. The vendor's files carry an identity
  rotation here and the vendor's code uses only the translation: the tag (solvePnP) frame is taken to be
  turned 180 degrees about z relative to the world, which is why the vendor negates x and y.
- optional ``white_area_pose_cam`` (4x4, the tag in the camera frame) and ``plane`` (a, b, c, d of the
  table plane in the depth camera's frame).
- ours, optional: ``hand2cam_tf_matrix`` (4x4, T_tool_cam: the camera in the tool frame; the key the
  vendor's later versions use for the same thing).

Other keys are kept as they were and written back.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from armsight.config.yaml_io import homogeneous, matrix, number_list, read_yaml, require, rotation, write_yaml
from armsight.geometry.transforms import invert_T, make_T, rot_z
from armsight.geometry.work_area import WORK_AREA_HALF_SIZE

KNOWN_KEYS = ("extristric", "corners", "white_area_pose_world", "white_area_pose_cam", "plane",
              "hand2cam_tf_matrix")
# The tag (solvePnP) frame relative to the world, as the vendor's "negate x and y" assumes.
R_WORLD_TAG_VENDOR = rot_z(np.pi)
WHITE_AREA_HALF_SIZE = WORK_AREA_HALF_SIZE  # along the tag's x and y, metres


def default_transform_path() -> Path:
    """Consistent with the simulator's observation pose and its calibration tag."""
    return Path(str(resources.files("armsight.config").joinpath("defaults/transform.yaml")))


def white_area_corners(half_x: float = WHITE_AREA_HALF_SIZE[0], half_y: float = WHITE_AREA_HALF_SIZE[1]) -> np.ndarray:
    """(5, 3): the four corners in the vendor's order, then the centre, in the tag frame."""
    return np.array([[half_x, half_y, 0.0], [-half_x, half_y, 0.0], [-half_x, -half_y, 0.0],
                     [half_x, -half_y, 0.0], [0.0, 0.0, 0.0]])


@dataclass
class TransformConfig:
    tag_t_cam: np.ndarray  # (3,) extristric row 0
    tag_R_cam: np.ndarray  # (3, 3) extristric rows 1-3
    corners: np.ndarray  # (N, 3), the centre last
    white_area_pose_world: np.ndarray  # (4, 4)
    white_area_pose_cam: np.ndarray | None = None  # (4, 4)
    plane: np.ndarray | None = None  # (4,)
    hand2cam_tf_matrix: np.ndarray | None = None  # (4, 4) T_tool_cam
    source: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)  # unknown keys, in file order

    @property
    def extristric(self) -> np.ndarray:
        """(4, 3) as the file holds it."""
        return np.vstack([self.tag_t_cam.reshape(1, 3), self.tag_R_cam])

    @property
    def T_cam_tag(self) -> np.ndarray:
        return make_T(self.tag_R_cam, self.tag_t_cam)

    @property
    def T_world_tag(self) -> np.ndarray:
        """The tag pose the vendor's mapping implies: white_area_pose_world's translation, turned 180 degrees
        about z (the vendor negates x and y)."""
        return make_T(R_WORLD_TAG_VENDOR, self.white_area_pose_world[:3, 3])

    @property
    def T_world_cam(self) -> np.ndarray:
        """The camera at the observation pose, as this file implies it."""
        return self.T_world_tag @ invert_T(self.T_cam_tag)

    def to_document(self) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "extristric": self.extristric.tolist(),
            "corners": np.asarray(self.corners, dtype=float).tolist(),
            "white_area_pose_world": np.asarray(self.white_area_pose_world, dtype=float).tolist(),
        }
        if self.white_area_pose_cam is not None:
            doc["white_area_pose_cam"] = np.asarray(self.white_area_pose_cam, dtype=float).tolist()
        if self.plane is not None:
            doc["plane"] = np.asarray(self.plane, dtype=float).tolist()
        if self.hand2cam_tf_matrix is not None:
            doc["hand2cam_tf_matrix"] = np.asarray(self.hand2cam_tf_matrix, dtype=float).tolist()
        doc.update(self.extra)
        return doc

    @classmethod
    def from_tag_pose(cls, T_cam_tag: np.ndarray, white_area_world_t: np.ndarray,
                      hand2cam_tf_matrix: np.ndarray | None = None, plane: np.ndarray | None = None,
                      extra: dict[str, Any] | None = None) -> TransformConfig:
        """What the vendor's calibration writes: the tag pose in the camera, the white area's world position
        (identity rotation, as the vendor's files carry it) and the tag pose again as white_area_pose_cam."""
        T_cam_tag = np.asarray(T_cam_tag, dtype=float)
        return cls(tag_t_cam=T_cam_tag[:3, 3].copy(), tag_R_cam=T_cam_tag[:3, :3].copy(),
                   corners=white_area_corners(), white_area_pose_world=make_T(np.eye(3), white_area_world_t),
                   white_area_pose_cam=T_cam_tag.copy(), plane=plane, hand2cam_tf_matrix=hand2cam_tf_matrix,
                   extra=dict(extra or {}))


def parse_transform(doc: dict[str, Any], source: str = "<transform>") -> TransformConfig:
    ext = matrix(require(doc, "extristric", source), (4, 3), source, "extristric")
    R = rotation(ext[1:], source, "extristric")
    corners = matrix(require(doc, "corners", source), (None, 3), source, "corners")
    wapw = homogeneous(require(doc, "white_area_pose_world", source), source, "white_area_pose_world")
    wapc = homogeneous(doc["white_area_pose_cam"], source, "white_area_pose_cam") \
        if doc.get("white_area_pose_cam") is not None else None
    plane = number_list(doc["plane"], 4, source, "plane") if doc.get("plane") is not None else None
    h2c = homogeneous(doc["hand2cam_tf_matrix"], source, "hand2cam_tf_matrix") \
        if doc.get("hand2cam_tf_matrix") is not None else None
    extra = {k: v for k, v in doc.items() if k not in KNOWN_KEYS}
    # keep explicit nulls of optional keys so they are written back as they came
    for k in ("white_area_pose_cam", "plane", "hand2cam_tf_matrix"):
        if k in doc and doc[k] is None:
            extra[k] = None
    return TransformConfig(tag_t_cam=ext[0].copy(), tag_R_cam=R.copy(), corners=corners,
                           white_area_pose_world=wapw, white_area_pose_cam=wapc, plane=plane,
                           hand2cam_tf_matrix=h2c, source=source, extra=extra)


def read_transform(path: str | Path | None = None) -> TransformConfig:
    """Read a transform.yaml (the shipped, simulator-consistent one when ``path`` is None)."""
    p = Path(path) if path is not None else default_transform_path()
    return parse_transform(read_yaml(p), str(p))


def write_transform(path: str | Path, cfg: TransformConfig, header: str | None = None) -> Path:
    return write_yaml(path, cfg.to_document(), header=header)


def read_hand_camera(path: str | Path) -> np.ndarray:
    """T_tool_cam from any YAML holding ``hand2cam_tf_matrix`` (transform.yaml, or what hand-eye writes)."""
    p = str(path)
    doc = read_yaml(p)
    return homogeneous(require(doc, "hand2cam_tf_matrix", p), p, "hand2cam_tf_matrix")
