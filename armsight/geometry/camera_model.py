"""The pinhole camera with plumb-bob lens distortion: project, unproject, distort and undistort points.

Pixel convention: OpenCV's (u right, v down, the centre of the top-left pixel at (0, 0)). Camera frame:
x right, y down, z forward along the optical axis. "Normalised" coordinates are (X/Z, Y/Z) before the lens.

Distortion (OpenCV's plumb bob, with the rational_polynomial extension when 8 coefficients are given)::

    r2 = x^2 + y^2
    radial = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3)
    x_d = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
    y_d = y radial + p1 (r2 + 2 y^2) + 2 p2 x y

The forward model (ideal -> distorted) is closed-form; its inverse is iterative. Two inverses are offered:
``"newton"`` (the default: Newton's method on the 2x2 Jacobian, converges to 1e-12 in a few steps) and
``"vendor"``, the vendor's USB-camera fix-point iteration (start at the distorted point, add the residual,
at most 100 steps, stop when the squared residual is below 1e-10), kept so its numbers can be reproduced.
The vendor names that function ``undistorted_to_distorted_pixel``, but it solves distort(x) = observed,
i.e. it undistorts an observed pixel; here it is :meth:`CameraModel.undistort_points` with
``method="vendor"``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from armsight.errors import ConfigError

UNDISTORT_METHODS = ("newton", "vendor")
VENDOR_MAX_ITER = 100
VENDOR_TOL = 1e-10  # on the squared residual in normalised coordinates, as the vendor writes it


def _coefficients(D: np.ndarray) -> np.ndarray:
    """D padded to the 8 coefficients (k1, k2, p1, p2, k3, k4, k5, k6)."""
    d = np.zeros(8)
    d[: len(D)] = D
    return d


def distort_normalized(xy: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Apply the lens model to ideal normalised points (..., 2); returns distorted normalised points."""
    xy = np.asarray(xy, dtype=float)
    k1, k2, p1, p2, k3, k4, k5, k6 = _coefficients(np.asarray(D, dtype=float))
    x, y = xy[..., 0], xy[..., 1]
    r2 = x * x + y * y
    radial = (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1.0 + r2 * (k4 + r2 * (k5 + r2 * k6)))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return np.stack([xd, yd], axis=-1)


def _distort_jacobian(x: np.ndarray, y: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, ...]:
    """Partial derivatives of (x_d, y_d) with respect to (x, y)."""
    k1, k2, p1, p2, k3, k4, k5, k6 = d
    r2 = x * x + y * y
    num = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    den = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6))
    dnum = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)  # d num / d r2
    dden = k4 + r2 * (2.0 * k5 + 3.0 * k6 * r2)
    radial = num / den
    drad = (dnum * den - num * dden) / (den * den)  # d radial / d r2; d r2/dx = 2x
    dxd_dx = radial + x * drad * 2.0 * x + 2.0 * p1 * y + p2 * 6.0 * x
    dxd_dy = x * drad * 2.0 * y + 2.0 * p1 * x + p2 * 2.0 * y
    dyd_dx = y * drad * 2.0 * x + p1 * 2.0 * x + 2.0 * p2 * y
    dyd_dy = radial + y * drad * 2.0 * y + p1 * 6.0 * y + 2.0 * p2 * x
    return dxd_dx, dxd_dy, dyd_dx, dyd_dy


def undistort_normalized(xy_d: np.ndarray, D: np.ndarray, method: str = "newton",
                         max_iter: int | None = None, tol: float | None = None) -> np.ndarray:
    """Invert :func:`distort_normalized`: ideal normalised points (..., 2) from distorted ones."""
    xy_d = np.asarray(xy_d, dtype=float)
    d = _coefficients(np.asarray(D, dtype=float))
    if not np.any(d):
        return xy_d.copy()
    if method == "vendor":
        return _undistort_vendor(xy_d, d, VENDOR_MAX_ITER if max_iter is None else max_iter,
                                 VENDOR_TOL if tol is None else tol)
    if method != "newton":
        raise ConfigError(f"unknown undistortion method; use one of {', '.join(UNDISTORT_METHODS)}",
                          key="method", value=method)
    max_iter = 20 if max_iter is None else max_iter
    tol = 1e-24 if tol is None else tol
    xy = xy_d.copy()
    for _ in range(max_iter):
        res = distort_normalized(xy, d) - xy_d
        if float(np.max(np.sum(res * res, axis=-1), initial=0.0)) < tol:
            break
        a, b, c, e = _distort_jacobian(xy[..., 0], xy[..., 1], d)
        det = a * e - b * c
        xy[..., 0] -= (e * res[..., 0] - b * res[..., 1]) / det
        xy[..., 1] -= (-c * res[..., 0] + a * res[..., 1]) / det
    return xy


def _undistort_vendor(xy_d: np.ndarray, d: np.ndarray, max_iter: int, tol: float) -> np.ndarray:
    """The vendor's fix-point iteration, point by point as written (each point stops on its own)."""
    flat = xy_d.reshape(-1, 2)
    out = flat.copy()
    active = np.ones(len(flat), dtype=bool)
    for _ in range(max_iter):
        if not active.any():
            break
        cur = out[active]
        res = flat[active] - distort_normalized(cur, d)
        done = np.sum(res * res, axis=-1) < tol
        idx = np.flatnonzero(active)
        out[idx[~done]] = cur[~done] + res[~done]
        active[idx[done]] = False
    return out.reshape(xy_d.shape)


def as_points(p: np.ndarray | list, dim: int) -> tuple[np.ndarray, bool]:
    """(N, dim) float array and whether the input was a single point."""
    a = np.asarray(p, dtype=float)
    if a.shape == (dim,):
        return a.reshape(1, dim), True
    if a.ndim != 2 or a.shape[1] != dim:
        raise ValueError(f"expected points of shape ({dim},) or (N, {dim}), got {a.shape}")
    return a, False


DEFAULT_FRAME_ID = "depth_cam_color_frame"


@dataclass(frozen=True, eq=False)
class CameraModel:
    """A camera as every part of armsight knows it: intrinsics K (3x3), distortion D (0, 4, 5 or 8
    coefficients), the image size in pixels and the frame its images are taken in. Camera sources deliver
    it with each frame, a camera_info file reads into one (:mod:`armsight.config.camera_info_file`), and the
    camera-info message of the graph carries it."""

    K: np.ndarray
    D: np.ndarray
    width: int
    height: int
    frame_id: str = DEFAULT_FRAME_ID

    def __post_init__(self) -> None:
        K = np.array(self.K, dtype=float)
        D = np.array(self.D, dtype=float).reshape(-1)
        if K.shape != (3, 3):
            raise ConfigError("K must be 3x3", key="K", value=K.shape)
        if not (K[0, 0] > 0 and K[1, 1] > 0) or K[2, 0] != 0 or K[2, 1] != 0 or K[2, 2] != 1:
            raise ConfigError("K must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0", key="K",
                              value=K.tolist())
        if len(D) not in (0, 4, 5, 8):
            raise ConfigError("D must hold 0, 4, 5 (plumb_bob) or 8 (rational_polynomial) coefficients",
                              key="D", value=D.tolist())
        if self.width <= 0 or self.height <= 0:
            raise ConfigError("image size must be positive", key="width/height", value=(self.width, self.height))
        K.setflags(write=False)
        D.setflags(write=False)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        # Asked on every projection: worked out once (K and D are read-only from here on).
        object.__setattr__(self, "_distorted", bool(np.any(D != 0)))
        object.__setattr__(self, "_fx_s_cx_fy_cy", (float(K[0, 0]), float(K[0, 1]), float(K[0, 2]),
                                                    float(K[1, 1]), float(K[1, 2])))

    # ---- construction ------------------------------------------------------------------------------
    @classmethod
    def pinhole(cls, fx: float, fy: float, cx: float, cy: float, width: int, height: int) -> CameraModel:
        return cls(K=np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]]), D=np.zeros(5), width=width,
                   height=height)

    def without_distortion(self) -> CameraModel:
        """The same K with D = 0: the camera that an undistorted (rectified with the same K) image shows."""
        return CameraModel(K=self.K, D=np.zeros(5), width=self.width, height=self.height, frame_id=self.frame_id)

    def scaled(self, width: int, height: int) -> CameraModel:
        """The same camera at another image size: fx, cx scale with the width, fy, cy with the height."""
        if (width, height) == (self.width, self.height):
            return self
        sx, sy = width / self.width, height / self.height
        K = self.K.copy()
        K[0, 0] *= sx
        K[0, 2] *= sx
        K[1, 1] *= sy
        K[1, 2] *= sy
        return CameraModel(K=K, D=self.D, width=width, height=height, frame_id=self.frame_id)

    # ---- properties --------------------------------------------------------------------------------
    @property
    def fx(self) -> float:
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        return float(self.K[1, 2])

    @property
    def has_distortion(self) -> bool:
        return self._distorted

    @property
    def distortion_model(self) -> str:
        """The name sensor_msgs/CameraInfo gives D: eight coefficients are ``rational_polynomial``."""
        return "rational_polynomial" if len(self.D) == 8 else "plumb_bob"

    # ---- pixels <-> normalised ---------------------------------------------------------------------
    def _to_normalized(self, uv: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """(N, 2) normalised points, into ``out``'s first two columns when given."""
        fx, s, cx, fy, cy = self._fx_s_cx_fy_cy
        out = np.empty((len(uv), 2)) if out is None else out
        y = out[:, 1]
        np.divide(uv[:, 1] - cy, fy, out=y)
        np.divide(uv[:, 0] - cx - s * y, fx, out=out[:, 0])
        return out

    def _to_pixels(self, xy: np.ndarray) -> np.ndarray:
        fx, s, cx, fy, cy = self._fx_s_cx_fy_cy
        out = np.empty((len(xy), 2))
        out[:, 0] = fx * xy[:, 0] + s * xy[:, 1] + cx
        out[:, 1] = fy * xy[:, 1] + cy
        return out

    # ---- the lens ----------------------------------------------------------------------------------
    def distort_points(self, uv_ideal: np.ndarray | list) -> np.ndarray:
        """Pixels an ideal pinhole camera with this K would see -> the pixels this (distorting) camera sees."""
        uv, single = as_points(uv_ideal, 2)
        out = self._to_pixels(distort_normalized(self._to_normalized(uv), self.D)) if self.has_distortion \
            else uv.copy()
        return out[0] if single else out

    def undistort_points(self, uv: np.ndarray | list, method: str = "newton") -> np.ndarray:
        """Observed pixels -> the pixels an ideal pinhole camera with the same K would see (the inverse of
        :meth:`distort_points`). ``method="vendor"`` reproduces the vendor's USB-camera iteration."""
        uv, single = as_points(uv, 2)
        out = self._to_pixels(undistort_normalized(self._to_normalized(uv), self.D, method)) \
            if self.has_distortion else uv.copy()
        return out[0] if single else out

    # ---- 3D <-> pixels ---------------------------------------------------------------------------------
    def project(self, p_cam: np.ndarray | list) -> np.ndarray:
        """Points in the camera frame (3,) or (N, 3) -> pixels (2,) or (N, 2), lens included.
        Points at or behind the camera (Z <= 0) give NaN."""
        p, single = as_points(p_cam, 3)
        z = p[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = p[:, :2] / z[:, None]
        xy[z <= 0] = np.nan
        if self.has_distortion:
            xy = distort_normalized(xy, self.D)
        out = self._to_pixels(xy)
        return out[0] if single else out

    def unproject(self, uv: np.ndarray | list, method: str = "newton", normalize: bool = False) -> np.ndarray:
        """Pixels (2,) or (N, 2) -> rays in the camera frame (3,) or (N, 3): (x, y, 1) through the ideal
        normalised point, or unit vectors when ``normalize``. The lens is undone first."""
        uv, single = as_points(uv, 2)
        rays = np.empty((len(uv), 3))
        if self._distorted:
            rays[:, :2] = undistort_normalized(self._to_normalized(uv), self.D, method)
        else:
            self._to_normalized(uv, out=rays)
        rays[:, 2] = 1.0
        if normalize:
            rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        return rays[0] if single else rays

    def in_image(self, uv: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Boolean mask: pixel inside the image (by ``margin`` pixels at least)."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        return (uv[:, 0] >= -0.5 + margin) & (uv[:, 0] <= self.width - 0.5 - margin) & \
            (uv[:, 1] >= -0.5 + margin) & (uv[:, 1] <= self.height - 0.5 - margin)

    # ---- images ------------------------------------------------------------------------------------
    def undistort_image(self, image: np.ndarray) -> np.ndarray:
        """The image an ideal pinhole camera with the same K would take (:meth:`without_distortion`)."""
        if not self.has_distortion:
            return image
        return cv2.undistort(image, self.K, self.D)
