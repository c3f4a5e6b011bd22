"""Pixels to table coordinates and back: the ray through a pixel meets a horizontal plane z = h.

Two ways to know where the camera is:

- :class:`TableMapping`: any camera pose T_world_cam (forward kinematics composed with the hand-camera
  transform at any arm pose, :func:`armsight.robot.kinematics.camera_pose_pulses`; or the pose a
  transform.yaml implies). Exact ray-plane intersection in the
  world frame, the lens undone first.
- :class:`VendorTableMapping`: the vendor's method at the observation pose, step by step as the vendor's
  apps do it, so its numbers are the vendor's: shift the tag plane by h along the tag's normal
  (t' = t + R [0, 0, h]), intersect the pixel's ray with it (``pixels_to_world`` on the pinhole K), negate x
  and y, add white_area_pose_world's translation, set z = h, then apply calibration.yaml's ``pixel``
  correction (p * scale + offset). With a distorting (USB) camera the pixel is undistorted first with the
  vendor's iteration.

The two agree when the tag lies on the table plane z = 0 (the vendor's h is measured from the tag plane,
ours from the table) and the tag is turned 180 degrees about z relative to the world, as the vendor assumes.

Geometry sits below the config files and the robot: a mapping takes a camera pose however it was found, and
what it needs of a transform.yaml or calibration.yaml is written down here as a protocol that
:class:`armsight.config.transform_file.TransformConfig` and
:class:`armsight.config.calibration_file.CalibrationConfig` satisfy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from armsight.geometry.axis_correction import AxisCorrection
from armsight.geometry.camera_model import CameraModel, as_points
from armsight.geometry.transforms import invert_T, make_T, transform_points


class TagTransform(Protocol):
    """What a transform.yaml tells a mapping: the tag's pose in the camera (the vendor's ``extristric``),
    the tag frame in the world (``white_area_pose_world``) and the camera pose they imply."""

    @property
    def tag_t_cam(self) -> np.ndarray: ...

    @property
    def tag_R_cam(self) -> np.ndarray: ...

    @property
    def white_area_pose_world(self) -> np.ndarray: ...

    @property
    def T_world_cam(self) -> np.ndarray: ...


class PixelCorrection(Protocol):
    """What a calibration.yaml tells the vendor's mapping: the correction of pixel-to-table results."""

    @property
    def pixel(self) -> AxisCorrection: ...


# ---- the primitive -------------------------------------------------------------------------------------

def ray_plane_intersection(origin: np.ndarray, directions: np.ndarray, plane_point: np.ndarray,
                           plane_normal: np.ndarray) -> np.ndarray:
    """Where rays ``origin + s d`` (s > 0) meet the plane through ``plane_point`` with ``plane_normal``.

    ``directions`` (3,) or (N, 3); returns (3,) or (N, 3). Rays parallel to the plane or meeting it behind
    the origin give NaN.
    """
    d, single = as_points(directions, 3)
    o = np.asarray(origin, dtype=float).reshape(3)
    n = np.asarray(plane_normal, dtype=float).reshape(3)
    denom = d @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (np.asarray(plane_point, dtype=float).reshape(3) - o) @ n / denom
    s = np.where((np.abs(denom) > 1e-12) & (s > 0), s, np.nan)
    out = o + s[:, None] * d
    return out[0] if single else out


# ---- exact mapping from a camera pose ------------------------------------------------------------------

def pixel_to_world(uv: np.ndarray | list, camera: CameraModel, T_world_cam: np.ndarray, height: float = 0.0,
                   method: str = "newton") -> np.ndarray:
    """Pixels (2,) or (N, 2) -> points (3,) or (N, 3) on the world plane z = ``height``."""
    uv_a, single = as_points(uv, 2)
    rays_cam = camera.unproject(uv_a, method=method)
    T = np.asarray(T_world_cam, dtype=float)
    # ray_plane_intersection with the normal (0, 0, 1), written out: this runs several times per frame.
    d = rays_cam @ T[:3, :3].T
    o = T[:3, 3]
    dz = d[:, 2]
    s = np.full(len(dz), np.nan)
    np.divide(float(height) - o[2], dz, out=s, where=np.abs(dz) > 1e-12)
    s[~(s > 0)] = np.nan  # behind the camera, or a ray along the plane (NaN already)
    out = o + s[:, None] * d
    return out[0] if single else out


def world_to_pixel(p_world: np.ndarray | list, camera: CameraModel, T_world_cam: np.ndarray) -> np.ndarray:
    """World points (3,) or (N, 3) -> pixels (lens included); NaN behind the camera."""
    return camera.project(transform_points(invert_T(np.asarray(T_world_cam, dtype=float)), p_world))


def pixel_length(length: float, camera: CameraModel, T_world_cam: np.ndarray, at: np.ndarray | list,
                 direction: np.ndarray | list = (0.0, 1.0, 0.0)) -> float:
    """Pixels between the images of ``at`` and ``at + length * direction`` (world frame): the on-screen
    size of a table segment at a point, as the vendor's calculate_pixel_length gives it at the plane's
    origin (a float here; the vendor truncates to int)."""
    a = np.asarray(at, dtype=float).reshape(3)
    u = np.asarray(direction, dtype=float).reshape(3)
    u = u / np.linalg.norm(u)
    px = world_to_pixel(np.stack([a, a + length * u]), camera, T_world_cam)
    return float(np.linalg.norm(px[1] - px[0]))


@dataclass(frozen=True, eq=False)
class TableMapping:
    """A camera and where it is: pixel <-> world on horizontal planes."""

    camera: CameraModel
    T_world_cam: np.ndarray

    @classmethod
    def from_transform(cls, camera: CameraModel, transform: TagTransform) -> TableMapping:
        """The camera pose a transform.yaml implies (valid at the observation pose it was made at)."""
        return cls(camera, transform.T_world_cam)

    def pixel_to_world(self, uv: np.ndarray | list, height: float = 0.0) -> np.ndarray:
        return pixel_to_world(uv, self.camera, self.T_world_cam, height)

    def world_to_pixel(self, p_world: np.ndarray | list) -> np.ndarray:
        return world_to_pixel(p_world, self.camera, self.T_world_cam)

    def pixel_length(self, length: float, at: np.ndarray | list, direction: np.ndarray | list = (0.0, 1.0, 0.0)
                     ) -> float:
        return pixel_length(length, self.camera, self.T_world_cam, at, direction)


# ---- the vendor's functions, vectorised but with the vendor's arithmetic --------------------------------

def extrinsic_plane_shift(tvec: np.ndarray, rmat: np.ndarray, delta_z: float) -> tuple[np.ndarray, np.ndarray]:
    """The vendor's ``extristric_plane_shift``: the frame moved by ``delta_z`` along its own z axis."""
    tvec = np.asarray(tvec, dtype=float).reshape(3, 1)
    rmat = np.asarray(rmat, dtype=float)
    return tvec + rmat @ np.array([[0.0], [0.0], [delta_z]]), rmat


def vendor_pixels_to_world(uv: np.ndarray | list, K: np.ndarray, T_cam_plane: np.ndarray) -> np.ndarray:
    """The vendor's ``pixels_to_world``: pinhole rays (K only, no lens) meet the plane z = 0 of the frame
    whose pose in the camera is ``T_cam_plane``; returns points (N, 3) in that frame."""
    uv_a, single = as_points(uv, 2)
    T = np.asarray(T_cam_plane, dtype=float)
    invR = np.linalg.inv(T[:3, :3])
    R_inv_T = invR @ T[:3, 3]
    cam = np.linalg.inv(np.asarray(K, dtype=float)) @ np.vstack([uv_a.T, np.ones(len(uv_a))])
    world = invR @ cam
    scale = R_inv_T[2] / world[2]
    out = (scale * world).T - R_inv_T
    return out[0] if single else out


def vendor_world_to_pixels(points: np.ndarray | list, K: np.ndarray, T_cam_plane: np.ndarray) -> np.ndarray:
    """The vendor's ``world_to_pixels``: points in the plane's frame -> pinhole pixels (no lens)."""
    p, single = as_points(points, 3)
    T = np.asarray(T_cam_plane, dtype=float)
    cam = p @ T[:3, :3].T + T[:3, 3]
    h = cam @ np.asarray(K, dtype=float).T
    out = h[:, :2] / h[:, 2:3]
    return out[0] if single else out


def vendor_calculate_pixel_length(world_length: float, K: np.ndarray, T_cam_plane: np.ndarray) -> int:
    """The vendor's ``calculate_pixel_length``: the segment from the plane's origin along its y axis, in
    pixels, truncated to an int."""
    px = vendor_world_to_pixels(np.array([[0.0, 0.0, 0.0], [0.0, world_length, 0.0]]), K, T_cam_plane)
    return int(np.linalg.norm(px[1] - px[0]))


@dataclass(frozen=True, eq=False)
class VendorTableMapping:
    """The vendor's pixel-to-table method at the observation pose (see the module docstring)."""

    camera: CameraModel
    transform: TagTransform
    calibration: PixelCorrection | None = None
    _none: AxisCorrection = field(default_factory=AxisCorrection, repr=False)

    @property
    def correction(self) -> AxisCorrection:
        return self.calibration.pixel if self.calibration is not None else self._none

    def T_cam_plane(self, height: float) -> np.ndarray:
        """The vendor's ``projection_matrix``: the tag frame shifted by ``height`` along its normal."""
        t, R = extrinsic_plane_shift(self.transform.tag_t_cam, self.transform.tag_R_cam, height)
        return make_T(R, t.reshape(3))

    def _pinhole_pixels(self, uv: np.ndarray, undistort: bool | None) -> np.ndarray:
        if undistort is None:
            undistort = self.camera.has_distortion
        return self.camera.undistort_points(uv, method="vendor") if undistort else uv

    def pixel_to_world(self, uv: np.ndarray | list, height: float, correct: bool = True,
                       undistort: bool | None = None) -> np.ndarray:
        """Pixels (2,) or (N, 2) -> world points (3,) or (N, 3) with z = ``height``, the vendor's way.
        ``undistort`` None: only when the camera model has distortion (the vendor's USB-camera path)."""
        uv_a, single = as_points(uv, 2)
        local = vendor_pixels_to_world(self._pinhole_pixels(uv_a, undistort), self.camera.K,
                                       self.T_cam_plane(height))
        p = np.empty_like(local)
        p[:, 0] = -local[:, 0]
        p[:, 1] = -local[:, 1]
        p[:, 2] = 0.0
        p += self.transform.white_area_pose_world[:3, 3]
        p[:, 2] = height
        if correct:
            p = self.correction.apply(p)
        return p[0] if single else p

    def world_to_pixel(self, p_world: np.ndarray | list, correct: bool = True) -> np.ndarray:
        """The inverse of :meth:`pixel_to_world` (z of each point is its plane's height); lens included."""
        p, single = as_points(p_world, 3)
        if correct:
            p = self.correction.invert(p)
        local = p - self.transform.white_area_pose_world[:3, 3]
        out = np.empty((len(p), 2))
        for h in np.unique(p[:, 2]):
            sel = p[:, 2] == h
            pts = np.stack([-local[sel, 0], -local[sel, 1], np.zeros(int(sel.sum()))], axis=1)
            out[sel] = vendor_world_to_pixels(pts, self.camera.K, self.T_cam_plane(float(h)))
        if self.camera.has_distortion:
            out = self.camera.distort_points(out)
        return out[0] if single else out

    def pixel_length(self, world_length: float, height: float) -> int:
        """The vendor's calculate_pixel_length on the shifted plane (the apps' gripper size in pixels)."""
        return vendor_calculate_pixel_length(world_length, self.camera.K, self.T_cam_plane(height))
