"""Hand-eye calibration: several arm poses looking at the calibration tag -> T_tool_cam (cv2.calibrateHandEye).

Eye-in-hand: the tag is fixed on the table and the camera rides on the tool, so for every pose i
T_world_tool_i X T_cam_tag_i is the same T_world_tag. OpenCV's solvers are tried and the one whose X makes
those tag poses agree best is the starting point; then X and T_world_tag are refined together by
Levenberg-Marquardt on the tag corners' reprojection error over all poses (a single tag's solvePnP
rotation is good to about a degree, which the relative-motion solvers amplify; the corners themselves are
good to a tenth of a pixel). Residuals: the spread of the tag's world position (mm) and orientation
(degrees) over the poses with the final X, and the corners' RMS reprojection error (px).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from armsight.calibration.extrinsics import DEFAULT_TAG_ID, DEFAULT_TAG_SIZE, nominal_T_world_tag
from armsight.calibration.tag_views import levenberg_marquardt, observe_tag_views, rms_px, se3_exp
from armsight.config.camera_info_file import load_camera_info
from armsight.errors import ArmsightError
from armsight.geometry.camera_model import CameraModel
from armsight.geometry.table_mapping import world_to_pixel
from armsight.geometry.transforms import make_T, rotation_angle_deg, transform_points
from armsight.robot.kinematics import camera_pose_pulses, forward_kinematics_pulses
from armsight.robot.profile import RobotProfile
from armsight.vision.apriltags import tag_object_points, tag_pose

METHODS = {
    "tsai": cv2.CALIB_HAND_EYE_TSAI,
    "park": cv2.CALIB_HAND_EYE_PARK,
    "horaud": cv2.CALIB_HAND_EYE_HORAUD,
    "andreff": cv2.CALIB_HAND_EYE_ANDREFF,
    "daniilidis": cv2.CALIB_HAND_EYE_DANIILIDIS,
}
# Offsets (pulses of servos 1..5) from the observation pose: the tag stays in view, the views differ in
# yaw, tilt and distance, and the wrist rolls, so the rotations span all three axes.
POSE_OFFSETS = (
    (0, 0, 0, 0, 0), (-100, 0, 0, 0, 0), (100, 0, 0, 0, 0), (0, 0, 0, 0, -150), (0, 0, 0, 0, 150),
    (0, 25, -25, 0, 0), (0, -20, 30, 10, 0), (0, 0, 0, 50, 0), (0, 0, 0, 90, 0), (0, 30, 0, 0, 0),
    (-60, 15, -10, 30, 100), (60, -15, 20, 30, -100), (50, 20, -30, 20, 120), (-50, -10, 25, 60, -120),
)


def hand_eye_poses(profile: RobotProfile, offsets=POSE_OFFSETS, tag_size: float = DEFAULT_TAG_SIZE,
                   margin_px: float = 40.0, camera: CameraModel | None = None) -> list[tuple[int, ...]]:
    """The observation pose plus offsets, keeping those inside the joint limits where the nominal tag projects
    well inside the image."""
    cam = camera or load_camera_info()
    corners = transform_points(nominal_T_world_tag(), tag_object_points(tag_size))
    out = []
    for off in offsets:
        p = tuple(int(a + b) for a, b in zip(profile.poses.observation, off, strict=True))
        if not profile.within_limits(profile.angles_deg(p)):
            continue
        px = world_to_pixel(corners, cam, camera_pose_pulses(p, profile))
        if np.all(np.isfinite(px)) and np.all(cam.in_image(px, margin_px)):
            out.append(p)
    return out


@dataclass
class HandEyeResult:
    T_tool_cam: np.ndarray
    method: str  # the OpenCV solver that started the refinement
    poses: int
    position_spread_mm: float  # RMS distance of each pose's tag position from their mean
    rotation_spread_deg: float  # RMS angle of each pose's tag rotation from their mean
    reprojection_px: float  # RMS, tag corners projected with the mean tag pose through each pose's camera
    T_world_tag: np.ndarray  # the mean tag pose
    per_method: dict[str, float]  # position spread (mm) of every OpenCV solver, before the refinement

    def residuals(self) -> dict:
        return {"method": self.method, "poses": self.poses,
                "position_spread_mm": round(self.position_spread_mm, 4),
                "rotation_spread_deg": round(self.rotation_spread_deg, 4),
                "reprojection_px": round(self.reprojection_px, 4),
                "per_method_position_spread_mm": {k: round(v, 4) for k, v in self.per_method.items()}}


def _mean_rotation(Rs: np.ndarray) -> np.ndarray:
    U, _, Vt = np.linalg.svd(Rs.sum(axis=0))
    R = U @ Vt
    if np.linalg.det(R) < 0:
        U[:, -1] *= -1
        R = U @ Vt
    return R


def refine_hand_eye(X0: np.ndarray, T_world_tag0: np.ndarray, T_world_tool: list[np.ndarray], camera: CameraModel,
                    corners_px: list[np.ndarray], tag_size: float, iterations: int = 30
                    ) -> tuple[np.ndarray, np.ndarray, float]:
    """X and T_world_tag minimising the corners' reprojection error over all poses (Levenberg-Marquardt)."""
    obj = tag_object_points(tag_size)
    observed = np.concatenate([np.asarray(c, dtype=float).reshape(-1) for c in corners_px])

    def residual(params: np.ndarray) -> np.ndarray:
        X = X0 @ se3_exp(params[:6])
        Tt = T_world_tag0 @ se3_exp(params[6:])
        pw = transform_points(Tt, obj)
        px = [world_to_pixel(pw, camera, Tw @ X).reshape(-1) for Tw in T_world_tool]
        return np.concatenate(px) - observed

    x, r, _ = levenberg_marquardt(residual, np.zeros(12), np.full(12, 1e-6), iterations, tol=1e-10)
    return X0 @ se3_exp(x[:6]), T_world_tag0 @ se3_exp(x[6:]), rms_px(r)


def solve_hand_eye(T_world_tool: list[np.ndarray], T_cam_tag: list[np.ndarray], camera: CameraModel,
                   corners_px: list[np.ndarray], tag_size: float, methods: tuple[str, ...] = tuple(METHODS)
                   ) -> HandEyeResult:
    if len(T_world_tool) < 3:
        raise ArmsightError(f"hand-eye needs at least 3 poses that see the tag; got {len(T_world_tool)}")
    Rg = [T[:3, :3] for T in T_world_tool]
    tg = [T[:3, 3] for T in T_world_tool]
    Rc = [T[:3, :3] for T in T_cam_tag]
    tc = [T[:3, 3] for T in T_cam_tag]
    best = None
    per_method = {}
    for name in methods:
        R, t = cv2.calibrateHandEye(Rg, tg, Rc, tc, method=METHODS[name])
        X = make_T(R, t.ravel())
        tags = np.array([Tw @ X @ Tc for Tw, Tc in zip(T_world_tool, T_cam_tag, strict=True)])
        pos = tags[:, :3, 3]
        spread = float(np.sqrt(np.mean(np.sum((pos - pos.mean(axis=0)) ** 2, axis=1)))) * 1000
        per_method[name] = spread
        if best is None or spread < best[0]:
            best = (spread, name, X, tags)
    _, name, X0, tags = best
    T_world_tag0 = make_T(_mean_rotation(tags[:, :3, :3]), tags[:, :3, 3].mean(axis=0))
    X, T_world_tag, reproj = refine_hand_eye(X0, T_world_tag0, T_world_tool, camera, corners_px, tag_size)
    tags = np.array([Tw @ X @ Tc for Tw, Tc in zip(T_world_tool, T_cam_tag, strict=True)])
    pos = tags[:, :3, 3]
    spread = float(np.sqrt(np.mean(np.sum((pos - pos.mean(axis=0)) ** 2, axis=1)))) * 1000
    R_mean = _mean_rotation(tags[:, :3, :3])
    rot = float(np.sqrt(np.mean([rotation_angle_deg(T[:3, :3], R_mean) ** 2 for T in tags])))
    return HandEyeResult(T_tool_cam=X, method=name, poses=len(T_world_tool), position_spread_mm=spread,
                         rotation_spread_deg=rot, reprojection_px=reproj, T_world_tag=T_world_tag,
                         per_method=per_method)


def run_hand_eye(world, tag_id: int = DEFAULT_TAG_ID, tag_size: float = DEFAULT_TAG_SIZE, frames: int = 5,
                 poses: list[tuple[int, ...]] | None = None) -> tuple[HandEyeResult, list[list[int]]]:
    """Visit the poses, watch the tag at each, solve. Poses where the tag is not seen are skipped."""
    profile = world.profile
    camera = world.camera_info
    poses = poses or hand_eye_poses(profile, tag_size=tag_size, camera=camera)
    views, used = observe_tag_views(world, poses, tag_id, frames)
    T_wt = [forward_kinematics_pulses(v.pulses, profile).T_world_tool for v in views]
    T_ct = [tag_pose(v.corners, tag_size, camera.K, camera.D)[0] for v in views]
    return solve_hand_eye(T_wt, T_ct, camera, [v.corners for v in views], tag_size), used
