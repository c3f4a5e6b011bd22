"""A tiny painter's-algorithm renderer of cubes on a table for vision tests (no simulator needed)."""

from __future__ import annotations

import cv2
import numpy as np

from armsight.geometry.camera_model import CameraModel
from armsight.geometry.table_mapping import TableMapping, world_to_pixel
from armsight.robot.kinematics import camera_pose_pulses
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")

K_SIM = np.array([[450.0, 0.0, 320.0], [0.0, 450.0, 240.0], [0.0, 0.0, 1.0]])
T_OBS = camera_pose_pulses([500, 520, 210, 50, 500], profile=JETARM)
COLORS = {  # (top, side) BGR: the top is lit from above, the sides are darker
    "red": ((60, 50, 190), (40, 35, 130)),
    "green": ((60, 170, 40), (45, 120, 30)),
    "blue": ((190, 80, 30), (130, 55, 20)),
    "tag": ((235, 235, 235), (170, 170, 170)),
}


def sim_view(T_world_cam: np.ndarray = T_OBS, D: np.ndarray | None = None, K: np.ndarray = K_SIM,
             size: tuple[int, int] = (640, 480)) -> TableMapping:
    """The simulated wrist camera (optionally with a lens) at a pose."""
    return TableMapping(CameraModel(K=K, D=np.zeros(5) if D is None else D, width=size[0], height=size[1]),
                        T_world_cam)


def project(p_world: np.ndarray, K: np.ndarray = K_SIM, T_world_cam: np.ndarray = T_OBS) -> np.ndarray:
    """(N, 2) pinhole pixels of world points (N, 3)."""
    return world_to_pixel(p_world, CameraModel(K=K, D=np.zeros(5), width=640, height=480), T_world_cam)


def tag_face(tag_id: int, tag_size: float = 0.025, face: float = 0.03, px_per_m: float = 8000.0) -> np.ndarray:
    """The top-face texture of a tag block: the black-edged tag centred on a white square."""
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    n = int(round(tag_size * px_per_m))
    m = int(round((face - tag_size) / 2 * px_per_m))
    tag = cv2.aruco.generateImageMarker(d, tag_id, n)
    return cv2.cvtColor(cv2.copyMakeBorder(tag, m, m, m, m, cv2.BORDER_CONSTANT, value=235), cv2.COLOR_GRAY2BGR)


def cube_corners(x: float, y: float, yaw_deg: float, size: float = 0.03) -> np.ndarray:
    """(8, 3): bottom four then top four, counter-clockwise from above."""
    h = size / 2
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    loc = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
    xy = loc @ np.array([[c, -s], [s, c]]).T + (x, y)
    return np.vstack([np.column_stack([xy, np.zeros(4)]), np.column_stack([xy, np.full(4, size)])])


def render(cubes: list[tuple[str, float, float, float]], K: np.ndarray = K_SIM, T_world_cam: np.ndarray = T_OBS,
           size: tuple[int, int] = (640, 480), ss: int = 4, background: tuple[int, int, int] = (225, 228, 230),
           sides: bool = True) -> np.ndarray:
    """BGR image of cubes (label, x, y, yaw_deg) on a plain table, supersampled ``ss`` times."""
    W, H = size
    img = np.full((H * ss, W * ss, 3), background, np.uint8)
    cam = T_world_cam[:3, 3]
    order = sorted(cubes, key=lambda c: -np.hypot(c[1] - cam[0], c[2] - cam[1]))
    for label, x, y, yaw in order:
        top, side = COLORS["tag" if label.startswith("tag") else label]
        P = cube_corners(x, y, yaw)
        px = project(P, K, T_world_cam)
        faces = []
        if sides:
            for i in range(4):
                j = (i + 1) % 4
                mid = (P[i] + P[j]) / 2
                n = np.cross(P[j] - P[i], [0, 0, 1.0])
                if np.dot(n, cam - mid) > 0:
                    faces.append(([i, j, j + 4, i + 4], side))
        faces.append(([4, 5, 6, 7], top))
        for idx, col in faces:
            # a full-size pixel u covers supersampled pixels whose centres average to u * ss + (ss - 1) / 2
            poly = np.round((px[idx] * ss + (ss - 1) / 2.0) * 16).astype(np.int32)
            cv2.fillConvexPoly(img, poly, col, lineType=cv2.LINE_8, shift=4)
        if label.startswith("tag"):
            tex = tag_face(int(label[3:]))
            n = tex.shape[0]
            # texture corners: image top-left is the face's (-x, +y) corner (the tag upright seen from above,
            # +x to the right, +y up), matching cube_corners' top-face order 5, 4, 7, 6.
            src = np.float32([[0, 0], [n, 0], [n, n], [0, n]]) - 0.5
            dst = np.float32(px[[5, 4, 7, 6]] * ss + (ss - 1) / 2.0)
            Hm = cv2.getPerspectiveTransform(src, dst)
            warped = cv2.warpPerspective(tex, Hm, (W * ss, H * ss), flags=cv2.INTER_AREA)
            cover = cv2.warpPerspective(np.full((n, n), 255, np.uint8), Hm, (W * ss, H * ss)) > 127
            img[cover] = warped[cover]
    return cv2.resize(img, (W, H), interpolation=cv2.INTER_AREA)


def top_center_px(x: float, y: float, K: np.ndarray = K_SIM, T_world_cam: np.ndarray = T_OBS) -> np.ndarray:
    return project(np.array([[x, y, 0.03]]), K, T_world_cam)[0]
