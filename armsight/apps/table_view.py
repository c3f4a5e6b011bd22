"""What the table-top apps see at the observation pose: the pixel <-> table mapping, the work area's ROI and
the detector that runs there, wired from the GEOMETRY and VISION modules (no algorithm of its own).

``mapping="transform"`` puts the camera where the calibrated transform.yaml says it is at the observation pose
(and applies calibration.yaml's pixel correction to block positions); ``mapping="kinematics"`` puts it where
forward kinematics of the read-back pulses says.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Self

import numpy as np

from armsight.apps.flags import FlagContext, LabFlags, config_file, derived, flag
from armsight.config.catalogue import Catalogue, catalogue_for, default_catalogue
from armsight.errors import ConfigError
from armsight.geometry.camera_model import CameraModel
from armsight.geometry.table_mapping import TableMapping
from armsight.graph.messages import ObjectInfo
from armsight.robot.kinematics import camera_pose_pulses
from armsight.robot.profile import RobotProfile
from armsight.validate import warn
from armsight.vision.table_objects import BlockDetector, ObjectDetector, TableObject

MAPPINGS = ("transform", "kinematics")


@dataclass(frozen=True)
class TableConfig:
    """The configuration files a table-top app reads, read once and validated."""

    lab: Any  # LabConfig
    transform: Any  # TransformConfig
    calibration: Any  # CalibrationConfig
    mapping: str = "transform"
    catalogue: Catalogue | None = None  # the block labels (None: the shipped catalogue)

    @property
    def cat(self) -> Catalogue:
        return self.catalogue if self.catalogue is not None else default_catalogue()


def read_table_config(lab_path: Path | None, transform_path: Path | None, calibration_path: Path | None,
                      mapping: str = "transform", config_dir: Path | None = None) -> TableConfig:
    from armsight.config.calibration_file import read_calibration
    from armsight.config.lab_config import load_lab_config
    from armsight.config.transform_file import read_transform

    if mapping not in MAPPINGS:
        raise ConfigError(f"unknown mapping; use one of {', '.join(MAPPINGS)}", key="--mapping", value=mapping)
    for p, name in ((lab_path, "--lab-config"), (transform_path, "--transform"),
                    (calibration_path, "--calibration")):
        if p is not None and not Path(p).is_file():
            raise ConfigError("no such file", file=str(p), key=name)
    lab = load_lab_config(lab_path)
    return TableConfig(lab, read_transform(transform_path), read_calibration(calibration_path), mapping,
                       catalogue_for(config_dir, lab))


def table_config_warnings(cfg: TableConfig) -> list[str]:
    """What is implausible in the files a table-top app runs on (:mod:`armsight.config.plausibility`): the
    transform only when the mapping uses it, the ranges of the colours the catalogue looks for."""
    from armsight.config.plausibility import calibration_warnings, lab_warnings, transform_warnings

    out = transform_warnings(cfg.transform) if cfg.mapping == "transform" else []
    out += calibration_warnings(cfg.calibration)
    colours = [cfg.lab.get(entry) for entry in dict.fromkeys(cfg.cat.lab_entries.values()) if entry in cfg.lab]
    return out + lab_warnings(colours, cfg.lab.source)


# Builds the detector a view runs (the table configuration, the view's mapping, the labels to find).
DetectorFactory = Callable[["TableConfig", TableMapping, tuple[str, ...]], ObjectDetector]


class TableView:
    """Pixel <-> world at the observation pose, and the detector that runs there (``detector``, default
    :func:`block_detector`)."""

    def __init__(self, cfg: TableConfig, camera: CameraModel, pulses: list[int] | None, profile: RobotProfile,
                 labels: tuple[str, ...] | None = None, detector: DetectorFactory | None = None) -> None:
        self.cfg = cfg
        self.camera = camera
        if cfg.mapping == "kinematics":
            if pulses is None:
                raise ConfigError("the kinematics mapping needs servo positions read back", key="--mapping",
                                  value=cfg.mapping)
            self.mapping = TableMapping(self.camera, camera_pose_pulses(pulses, profile))
        else:
            self.mapping = TableMapping.from_transform(self.camera, cfg.transform)
        self.T_world_cam = self.mapping.T_world_cam
        self.labels = labels = cfg.cat.labels if labels is None else labels
        self._detector = (detector or block_detector)(cfg, self.mapping, labels)

    # ---- detection -----------------------------------------------------------------------------------

    @property
    def roi(self) -> Any:
        """The detector's work-area region (None when it has none)."""
        return getattr(self._detector, "roi", None)

    def detect(self, bgr: np.ndarray) -> list[TableObject]:
        """Every object the detector finds in the frame."""
        return self._detector.detect(bgr)


def block_detector(cfg: TableConfig, mapping: TableMapping, labels: tuple[str, ...]) -> ObjectDetector:
    """The default detector: every colour block and tag block in the work area, one pass over the frame,
    located with calibration.yaml's pixel correction (:class:`armsight.vision.table_objects.BlockDetector`)."""
    return BlockDetector(cfg.lab, mapping, labels, cfg.calibration.pixel, catalogue=cfg.cat)


def object_info(o: TableObject) -> ObjectInfo:
    """A located object as ``armsight_msgs/msg/ObjectInfo`` (for ``~/objects``)."""
    return ObjectInfo(label=o.label, kind=o.kind, center_x=float(o.center_px[0]), center_y=float(o.center_px[1]),
                      angle=float(o.angle_deg), corners=np.asarray(o.corners_px, dtype=np.float64).reshape(-1),
                      position_valid=True, position=np.asarray(o.position, dtype=np.float64), yaw_valid=True,
                      yaw=float(o.yaw_deg), score=1.0)


@dataclass(frozen=True)
class TableFlags(LabFlags):
    """The configuration flags of the table-top apps; ``resolve`` reads the files into ``table``."""

    transform: Path | None = flag(None, "transform.yaml (default: --config-dir's, else the shipped one)")
    calibration: Path | None = flag(None, "calibration.yaml (default: --config-dir's, else the shipped one)")
    mapping: str = flag("transform", "camera pose from transform.yaml (default) or from the arm's kinematics",
                        choices=MAPPINGS)
    table: TableConfig | None = derived()

    def read_table(self, ctx: FlagContext) -> TableConfig:
        if self.mapping == "kinematics" and not ctx.has_arm:
            raise ConfigError("the kinematics mapping reads the arm's pulses; without an arm use --mapping "
                              "transform", key="--mapping", value=self.mapping)
        table = read_table_config(config_file(self.lab_config, "--lab-config", "lab_config.yaml", ctx.config_dir),
                                  config_file(self.transform, "--transform", "transform.yaml", ctx.config_dir),
                                  config_file(self.calibration, "--calibration", "calibration.yaml",
                                              ctx.config_dir),
                                  self.mapping, ctx.config_dir)
        for text in table_config_warnings(table):
            warn(text)
        return table

    def resolve(self, ctx: FlagContext) -> Self:
        return replace(self, table=self.read_table(ctx))


UNKNOWN_BGR = (255, 0, 255)  # a label the catalogue does not know


def label_bgr(label: str, catalogue: Catalogue | None = None) -> tuple[int, int, int]:
    """A label's annotation colour (the catalogue's draw_bgr)."""
    cat = catalogue or default_catalogue()
    return cat[label].draw_bgr if label in cat else UNKNOWN_BGR


def draw_objects(bgr: np.ndarray, objects: list[TableObject], text: dict[int, str] | None = None,
                 bold: TableObject | None = None, catalogue: Catalogue | None = None) -> np.ndarray:
    """A copy of ``bgr`` with each object's top face outlined in its label's colour, its centre and a caption
    (``text[i]``, else the label); ``bold`` drawn thicker."""
    import cv2

    out = bgr.copy()
    for i, o in enumerate(objects):
        colour = label_bgr(o.label, catalogue)
        pts = np.asarray(o.corners_px, dtype=np.int32).reshape(-1, 1, 2)
        cv2.polylines(out, [pts], True, colour, 3 if o is bold else 2)
        cx, cy = int(round(o.center_px[0])), int(round(o.center_px[1]))
        cv2.circle(out, (cx, cy), 3, colour, -1)
        caption = text.get(i, o.label) if text else o.label
        cv2.putText(out, caption, (cx - 30, cy - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv2.LINE_AA)
    return out

