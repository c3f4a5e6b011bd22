"""Intrinsic calibration from chessboard images: corners, cv2.calibrateCamera, a camera_info."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from armsight.calibration.chessboard import Board
from armsight.errors import ConfigError
from armsight.geometry.camera_model import CameraModel

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
# A view whose corners miss the fit by more than this many times the median view's RMS (and by more than
# REJECT_MIN_PX) is left out and the camera solved again without it: a shadow edge or glare across the board
# moves its corners a pixel or two, which one view is enough to pull the principal point by several pixels.
REJECT_FACTOR = 4.0
REJECT_MIN_PX = 0.5


@dataclass
class IntrinsicsResult:
    camera: CameraModel
    rms_px: float
    per_view_rms_px: list[float]
    used: list[str]  # the views whose corners were found and kept
    skipped: list[str]
    rejected: list[str] = field(default_factory=list)  # found, but left out: they disagree with the others


def find_corners(gray: np.ndarray, board: Board) -> np.ndarray | None:
    """(cols*rows, 2) sub-pixel inner corners in OpenCV's order, or None when the board is not found."""
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    ok, corners = cv2.findChessboardCorners(gray, board.pattern_size, flags=flags)
    if not ok:
        return None
    corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), SUBPIX_CRITERIA)
    return corners.reshape(-1, 2).astype(np.float64)


def image_files(folder: str | Path) -> list[Path]:
    d = Path(folder)
    if not d.is_dir():
        raise ConfigError("not a folder of images", key="--images", value=str(d))
    files = sorted(p for p in d.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise ConfigError(f"no images ({', '.join(IMAGE_SUFFIXES)}) in the folder", key="--images", value=str(d))
    return files


def calibrate_intrinsics(images: Iterable[tuple[str, np.ndarray]], board: Board, fix_k3: bool = False,
                         reject_outliers: bool = True) -> IntrinsicsResult:
    """Calibrate from named images (BGR or gray); at least 3 views must show the whole board."""
    obj = board.object_points().astype(np.float32)
    obj_pts, img_pts, used, skipped = [], [], [], []
    size = None
    for name, img in images:
        gray = img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
        if size is None:
            size = gray.shape[::-1]
        elif gray.shape[::-1] != size:
            raise ConfigError("all images must have the same size", key=name, value=gray.shape[::-1])
        c = find_corners(gray, board)
        if c is None:
            skipped.append(name)
            continue
        obj_pts.append(obj)
        img_pts.append(c.astype(np.float32).reshape(-1, 1, 2))
        used.append(name)
    if len(used) < 3:
        raise ConfigError(f"the {board.cols}x{board.rows} board was found in {len(used)} views; need at least 3",
                          key="--images", value=skipped[:5])
    flags = cv2.CALIB_FIX_K3 if fix_k3 else 0

    def solve(keep: list[int]) -> tuple[float, np.ndarray, np.ndarray, list[float]]:
        o_pts, i_pts = [obj_pts[k] for k in keep], [img_pts[k] for k in keep]
        rms, K, D, rvecs, tvecs = cv2.calibrateCamera(o_pts, i_pts, size, None, None, flags=flags)
        per_view = []
        for o, i, r, t in zip(o_pts, i_pts, rvecs, tvecs, strict=True):
            proj, _ = cv2.projectPoints(o, r, t, K, D)
            per_view.append(float(np.sqrt(np.mean(np.sum((proj - i).reshape(-1, 2) ** 2, axis=1)))))
        return float(rms), K, D, per_view

    keep = list(range(len(used)))
    rms, K, D, per_view = solve(keep)
    limit = max(REJECT_FACTOR * float(np.median(per_view)), REJECT_MIN_PX)
    good = [k for k, e in zip(keep, per_view, strict=True) if e <= limit]
    rejected: list[str] = []
    if reject_outliers and 3 <= len(good) < len(keep):
        rejected = [used[k] for k in keep if k not in good]
        keep = good
        rms, K, D, per_view = solve(keep)
    camera = CameraModel(K=K, D=D.reshape(-1)[:5], width=size[0], height=size[1])
    return IntrinsicsResult(camera=camera, rms_px=rms, per_view_rms_px=per_view, used=[used[k] for k in keep],
                            skipped=skipped, rejected=rejected)


def calibrate_intrinsics_folder(folder: str | Path, board: Board, fix_k3: bool = False) -> IntrinsicsResult:
    def load():
        for p in image_files(folder):
            img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
            if img is None:
                raise ConfigError("cannot read the image", file=str(p))
            yield p.name, img

    return calibrate_intrinsics(load(), board, fix_k3=fix_k3)


def intrinsics_error(estimate: CameraModel, truth: CameraModel, step_px: int = 20) -> dict:
    """How far ``estimate`` is from ``truth``: focal and principal-point errors, and the pixel a ray lands on
    through the one against the other over the image (a grid, every ``step_px``; median and max, px)."""
    u, v = np.meshgrid(np.arange(step_px / 2, truth.width, step_px), np.arange(step_px / 2, truth.height, step_px))
    uv = np.stack([u.ravel(), v.ravel()], axis=1)
    rays = truth.unproject(uv)
    d = np.linalg.norm(estimate.project(rays) - uv, axis=1)
    return {"fx_err_pct": round(100 * (estimate.fx / truth.fx - 1), 4),
            "fy_err_pct": round(100 * (estimate.fy / truth.fy - 1), 4),
            "cx_err_px": round(estimate.cx - truth.cx, 4), "cy_err_px": round(estimate.cy - truth.cy, 4),
            "ray_err_px_median": round(float(np.median(d)), 4), "ray_err_px_max": round(float(d.max()), 4)}
