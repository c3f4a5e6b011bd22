"""The sorting detector's answer worked out by the plain functions, step by step: what its one-pass path (buffers
kept between frames, outlines fitted together, tags as arrays) must reproduce."""

from __future__ import annotations

import cv2
import numpy as np

from armsight.vision.sorting_detector import SortingDetector


def plain_detections(det: SortingDetector, bgr: np.ndarray) -> list:
    """What ``det.detect`` must give, by the plain functions one outline and one tag at a time (a new image
    for every step, the one-outline fit, the tag objects), as (label, centre, yaw, corners, world point, world
    yaw, split) rows."""
    from armsight.vision.apriltags import TagDetector
    from armsight.vision.blob import normalize_yaw_deg
    from armsight.vision.color_detect import blur_to_lab, color_mask

    roi, cfg = det.roi, det.config
    lab = blur_to_lab(roi.crop(bgr))
    lo, hi = cfg.area_range
    rows = []
    for name, r in det.ranges:
        contours, _ = cv2.findContours(color_mask(lab, r), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        for c in contours:
            area = cv2.contourArea(c)
            if area >= cfg.min_contour_area:
                for d in det._fitted_detections(name, c, area, (roi.x, roi.y), lo, hi):
                    rows.append((d.label, d.center, d.yaw_deg, d.corners, d.p_world, d.world_yaw_deg, d.split))
    for t in TagDetector(det.tags.params, ids=det.tags.ids).detect(lab[:, :, 0]):
        corners = t.corners + (roi.x, roi.y)
        xy = det.view.to_plane(np.vstack([_diag(corners), corners]))
        e = xy[2] - xy[1]
        d = corners[1] - corners[0]
        rows.append((f"tag{t.id}", _diag(corners), float(normalize_yaw_deg(np.degrees(np.arctan2(d[1], d[0])))),
                     corners, np.array([xy[0, 0], xy[0, 1], det.view.height]),
                     float(normalize_yaw_deg(np.degrees(np.arctan2(e[1], e[0])), 360.0)), False))
    return rows


def _diag(corners: np.ndarray) -> tuple[float, float]:
    from armsight.vision.apriltags import diagonal_intersection

    return diagonal_intersection(corners)


def assert_same_detections(dets: list, rows: list, tol: float = 1e-9) -> None:
    assert [(d.label, d.split) for d in dets] == [(r[0], r[6]) for r in rows]
    for d, (_, centre, yaw, corners, p_world, world_yaw, _) in zip(dets, rows, strict=True):
        assert np.allclose(d.center, centre, rtol=0, atol=tol)
        assert abs(d.yaw_deg - yaw) <= tol and abs(d.world_yaw_deg - world_yaw) <= tol
        assert np.allclose(d.corners, corners, rtol=0, atol=tol)
        assert np.allclose(d.p_world, p_world, rtol=0, atol=tol)

