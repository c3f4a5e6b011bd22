"""Perspective transforms: the course's four-point homography, and a bird's-eye view of the work area.

The course's perspective-transform lesson picks four points of a planar quadrilateral in the image, maps
them to a rectangle with ``cv2.getPerspectiveTransform`` and warps with ``cv2.warpPerspective``.
:func:`four_point_transform` is that lesson as a function. :func:`birds_eye_view` does the same with the
four points computed from the camera model instead of clicked: the work area's corners (on a plane at a
given height) projected into the image, mapped to a metric top view with a grid drawn on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from armsight.geometry.table_mapping import TableMapping
from armsight.geometry.work_area import WORK_AREA_CENTRE, WORK_AREA_SIZE


def order_corners(pts: np.ndarray) -> np.ndarray:
    """Four image points in the order top-left, top-right, bottom-right, bottom-left (by u + v and v - u)."""
    p = np.asarray(pts, dtype=np.float64).reshape(4, 2)
    s, d = p.sum(axis=1), p[:, 1] - p[:, 0]
    out = np.array([p[np.argmin(s)], p[np.argmin(d)], p[np.argmax(s)], p[np.argmax(d)]])
    if len({tuple(x) for x in out}) != 4:
        raise ValueError("the four points do not form a proper quadrilateral")
    return out


def four_point_homography(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """3x3 H mapping the four ``src`` points (4, 2) onto ``dst`` (4, 2): ``cv2.getPerspectiveTransform``."""
    return cv2.getPerspectiveTransform(np.asarray(src, dtype=np.float32).reshape(4, 2),
                                       np.asarray(dst, dtype=np.float32).reshape(4, 2))


def apply_homography(H: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Points (N, 2) through H (with the perspective divide)."""
    p = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
    q = np.hstack([p, np.ones((len(p), 1))]) @ np.asarray(H, dtype=np.float64).T
    return q[:, :2] / q[:, 2:3]


def four_point_transform(image: np.ndarray, corners: np.ndarray, size: tuple[int, int] | None = None
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The course's lesson: warp the quadrilateral ``corners`` (any order) to an upright rectangle.

    ``size`` (width, height) of the output; None: the quadrilateral's longer opposite sides. Returns the warped
    image, H (image -> warped) and its inverse.
    """
    tl, tr, br, bl = order_corners(corners)
    if size is None:
        w = int(round(max(np.linalg.norm(br - bl), np.linalg.norm(tr - tl))))
        h = int(round(max(np.linalg.norm(tr - br), np.linalg.norm(tl - bl))))
        size = (max(w, 1), max(h, 1))
    w, h = size
    dst = np.array([[0, 0], [w - 1, 0], [w - 1, h - 1], [0, h - 1]], dtype=np.float64)
    H = four_point_homography(np.array([tl, tr, br, bl]), dst)
    warped = cv2.warpPerspective(image, H, (w, h), flags=cv2.INTER_LINEAR)
    return warped, H, np.linalg.inv(H)


@dataclass(frozen=True)
class BirdsEye:
    """A top view: ``image``, ``H`` (source image pixels -> top-view pixels) and the metric frame.

    Top-view pixel (col, row) of world (x, y): col = (y_max - y) * px_per_m, row = (x_max - x) * px_per_m,
    so the robot's forward (+x) is up and its left (+y) is left, as seen standing behind the base.
    """

    image: np.ndarray
    H: np.ndarray
    px_per_m: float
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    height: float

    def world_to_view(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        return np.stack([(self.y_range[1] - xy[:, 1]) * self.px_per_m,
                         (self.x_range[1] - xy[:, 0]) * self.px_per_m], axis=1)

    def view_to_world(self, cr: np.ndarray) -> np.ndarray:
        cr = np.asarray(cr, dtype=np.float64).reshape(-1, 2)
        return np.stack([self.x_range[1] - cr[:, 1] / self.px_per_m,
                         self.y_range[1] - cr[:, 0] / self.px_per_m], axis=1)


def birds_eye_view(image: np.ndarray, mapping: TableMapping, height: float = 0.0,
                   centre: tuple[float, float] = WORK_AREA_CENTRE[:2], size: tuple[float, float] = WORK_AREA_SIZE,
                   margin: float = 0.01, px_per_m: float = 2000.0, grid_step: float | None = 0.01,
                   label_every: int = 5) -> BirdsEye:
    """The work area (``size`` along x, y around ``centre``, plus ``margin``) on the plane z = ``height``,
    seen from straight above at ``px_per_m``, with grid lines every ``grid_step`` metres (labelled in cm
    every ``label_every`` lines; None: no grid).

    A distorting camera's image is undistorted first, so the four-point homography is exact.
    """
    hx, hy = size[0] / 2 + margin, size[1] / 2 + margin
    x_range = (centre[0] - hx, centre[0] + hx)
    y_range = (centre[1] - hy, centre[1] + hy)
    view = BirdsEye(image=np.empty(0), H=np.eye(3), px_per_m=px_per_m, x_range=x_range, y_range=y_range,
                    height=height)
    corners_world = np.array([[x_range[1], y_range[1]], [x_range[1], y_range[0]],
                              [x_range[0], y_range[0]], [x_range[0], y_range[1]]])  # tl, tr, br, bl of the view
    pinhole = mapping.camera.without_distortion()
    src = TableMapping(pinhole, mapping.T_world_cam).world_to_pixel(
        np.hstack([corners_world, np.full((4, 1), height)]))
    dst = view.world_to_view(corners_world)
    H = four_point_homography(src, dst)
    w = int(round((y_range[1] - y_range[0]) * px_per_m))
    h = int(round((x_range[1] - x_range[0]) * px_per_m))
    top = cv2.warpPerspective(mapping.camera.undistort_image(image), H, (w, h), flags=cv2.INTER_LINEAR)
    if grid_step:
        draw_metric_grid(top, view, grid_step, label_every)
    return BirdsEye(image=top, H=H, px_per_m=px_per_m, x_range=x_range, y_range=y_range, height=height)


def draw_metric_grid(top: np.ndarray, view: BirdsEye, step: float = 0.01, label_every: int = 5,
                     color: tuple[int, int, int] = (0, 200, 255), major_color: tuple[int, int, int] = (0, 90, 255)
                     ) -> np.ndarray:
    """Grid lines of constant world x and y every ``step`` metres on a top view (in place)."""
    h, w = top.shape[:2]
    eps = 1e-9

    def lines(lo: float, hi: float) -> list[tuple[int, float]]:
        k0, k1 = int(np.ceil(lo / step - eps)), int(np.floor(hi / step + eps))
        return [(k, k * step) for k in range(k0, k1 + 1)]

    font = cv2.FONT_HERSHEY_SIMPLEX
    for k, x in lines(*view.x_range):
        row = int(round((view.x_range[1] - x) * view.px_per_m))
        major = k % label_every == 0
        cv2.line(top, (0, row), (w - 1, row), major_color if major else color, 2 if major else 1, cv2.LINE_AA)
        if major:
            cv2.putText(top, f"x={x * 100:.0f}cm", (4, max(row - 4, 12)), font, 0.45, major_color, 1, cv2.LINE_AA)
    for k, y in lines(*view.y_range):
        col = int(round((view.y_range[1] - y) * view.px_per_m))
        major = k % label_every == 0
        cv2.line(top, (col, 0), (col, h - 1), major_color if major else color, 2 if major else 1, cv2.LINE_AA)
        if major:
            cv2.putText(top, f"y={y * 100:.0f}cm", (col + 3, h - 6), font, 0.45, major_color, 1, cv2.LINE_AA)
    return top
