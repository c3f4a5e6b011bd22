"""The course's per-frame sorting detection, reimplemented faithfully as the speed baseline of ``bench vision``.

What the vendor's sorting node does for every frame (HED, its edge network, left out; we cannot ship its
weights): read ``lab_config.yaml`` again, then for each target colour blur the whole frame, convert it to
LAB, ``inRange``, erode, dilate, take external contours and keep those inside the area gate as minimum-area
rectangles; then convert the frame to grey and run a dedicated AprilTag library (pupil_apriltags, tag36h11)
over the full frame at decimation 1 with pose estimation. Nothing is cached between frames except the tag
detector object, which the node builds once.

:class:`LeanSeedPipeline` is the same pipeline written without its avoidable waste, the fairer baseline:
``lab_config.yaml`` read once, one blur and one LAB conversion per frame shared by all colours, and the tag
library at ``quad_decimate=2`` (on the bench's frames it finds the same tags as at 1). Everything else (full
frame, per-colour erode and dilate, a rectangle per contour, the grey conversion, tag poses) is kept.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml


@dataclass(frozen=True)
class SeedDetection:
    label: str
    center: tuple[float, float]
    yaw_deg: float
    area: float


class SeedPipeline:
    quad_decimate = 1.0

    def __init__(self, lab_config_path: str | Path, K: np.ndarray, colors=("red", "green", "blue"),
                 tag_size: float = 0.025, area_range=(500.0, 7000.0)) -> None:
        from pupil_apriltags import Detector

        self.path = str(lab_config_path)
        self.colors = colors
        self.camera_params = (float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2]))
        self.tag_size = tag_size
        self.area_range = area_range
        self.detector = Detector(families="tag36h11", nthreads=1, quad_decimate=self.quad_decimate)
        self.kernel = np.ones((3, 3), np.uint8)

    def close(self) -> None:
        """Free the AprilTag detector in the order its C library needs.

        pupil_apriltags' ``Detector.__del__`` destroys the tag families before the detector, whose destroy
        then walks the freed families (a use-after-free valgrind shows, pupil-labs/apriltags#39): it aborted
        the bench now and then with "corrupted size vs. prev_size". Destroying the detector first, then the
        families, and disarming ``__del__`` avoids it.
        """
        d = getattr(self, "detector", None)
        if d is None or getattr(d, "tag_detector_ptr", None) is None:
            return
        d.libc.apriltag_detector_destroy.restype = None
        d.libc.apriltag_detector_destroy(d.tag_detector_ptr)
        d.tag_detector_ptr = None
        d.libc.tag36h11_destroy.restype = None
        for family in d.tag_families.values():
            d.libc.tag36h11_destroy(family)
        d.tag_families = {}
        self.detector = None

    def __del__(self) -> None:
        self.close()

    def _ranges(self) -> dict:
        with open(self.path) as f:
            return yaml.safe_load(f)["/**"]["ros__parameters"]["color_range_list"]

    def _lab(self, bgr: np.ndarray, name: str) -> np.ndarray:
        """The course blurs and converts the whole frame again for every colour."""
        blur = cv2.GaussianBlur(bgr, (3, 3), 3)
        return cv2.cvtColor(blur, cv2.COLOR_BGR2LAB)

    def _frame_start(self) -> None:
        """Per-frame preparation shared by all colours (the course has none)."""

    def detect(self, bgr: np.ndarray) -> list[SeedDetection]:
        ranges = self._ranges()
        self._frame_start()
        out: list[SeedDetection] = []
        for name in self.colors:
            lab = self._lab(bgr, name)
            mask = cv2.inRange(lab, tuple(ranges[name]["min"]), tuple(ranges[name]["max"]))
            eroded = cv2.erode(mask, cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3)))
            dilated = cv2.dilate(eroded, cv2.getStructuringElement(cv2.MORPH_RECT, (3, 3)))
            contours = cv2.findContours(dilated, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[-2]
            for c in contours:
                area = abs(cv2.contourArea(c))
                if self.area_range[0] < area < self.area_range[1]:
                    (cx, cy), _, ang = cv2.minAreaRect(c)
                    out.append(SeedDetection(name, (float(cx), float(cy)), float(ang), float(area)))
        gray = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
        for t in self.detector.detect(gray, estimate_tag_pose=True, camera_params=self.camera_params,
                                      tag_size=self.tag_size):
            c = t.center
            d = t.corners[1] - t.corners[0]
            out.append(SeedDetection(f"tag{t.tag_id}", (float(c[0]), float(c[1])),
                                     float(np.degrees(np.arctan2(d[1], d[0]))), 0.0))
        return out


class LeanSeedPipeline(SeedPipeline):
    """The course's pipeline without its avoidable waste (see the module docstring)."""

    quad_decimate = 2.0

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._range_table = super()._ranges()
        self._frame_lab: np.ndarray | None = None

    def _ranges(self) -> dict:
        return self._range_table

    def _frame_start(self) -> None:
        self._frame_lab = None

    def _lab(self, bgr: np.ndarray, name: str) -> np.ndarray:
        if self._frame_lab is None:
            self._frame_lab = super()._lab(bgr, name)
        return self._frame_lab
