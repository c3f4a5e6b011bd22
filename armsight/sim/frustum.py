"""Which geoms a fixed camera cannot see at all: their bounding sphere lies wholly outside its view frustum.

mjv_updateScene hands every geom of the visible groups to the renderer, and llvmpipe transforms, clips and
bins each one's triangles on the calling thread before it finds nothing to draw. From the wrist camera most
of the arm (behind the camera) and the place-zone outlines (beside the view) never reach a pixel: about 30 of a
scene's 46 geoms. A geom whose bounding sphere is outside one of the frustum's six planes has every vertex
outside it, so no fragment of it is drawn and leaving it out of the scene changes no pixel. Unless it shows
another way: a geom out of view can cast a shadow into it or be seen in a reflection, so a model with a
shadow-casting light or a reflective material is never culled.
"""

from __future__ import annotations

import mujoco
import numpy as np

# Geom types MuJoCo draws inside the bounding sphere ``geom_rbound`` (planes have none, meshes, height fields
# and flexes are always drawn).
_BOUNDED_TYPES = tuple(int(t) for t in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CAPSULE,
                                        mujoco.mjtGeom.mjGEOM_ELLIPSOID, mujoco.mjtGeom.mjGEOM_CYLINDER,
                                        mujoco.mjtGeom.mjGEOM_BOX))
# The sphere grown a little for float32 vertices and the renderer's arithmetic: nothing near a plane is left out.
_REL_MARGIN, _ABS_MARGIN = 1e-4, 1e-5


def cullable(model: mujoco.MjModel) -> bool:
    """Whether a geom out of view is out of every picture of ``model``: no light casts shadows, nothing reflects."""
    return not (np.any(model.light_castshadow) or np.any(model.mat_reflectance > 0))


class FrustumCull:
    """The geoms of ``model`` outside fixed camera ``cam_id``'s frustum, as the renderer draws it into a
    viewport of ``aspect`` (width / height): ``glcam`` is the scene's camera after an mjv_updateScene with that
    camera (near and far planes, the frustum's extent at the near plane; constant for a fixed camera)."""

    def __init__(self, model: mujoco.MjModel, cam_id: int, glcam: mujoco.MjvGLCamera, aspect: float) -> None:
        self._cam = int(cam_id)
        self.near, self.far = float(glcam.frustum_near), float(glcam.frustum_far)
        if glcam.orthographic or self.near <= 0:
            raise ValueError("frustum culling needs a perspective camera")
        bottom, top = float(glcam.frustum_bottom), float(glcam.frustum_top)
        # mjr_render's half width: the camera's own, else the viewport's aspect applied to the height.
        half = float(glcam.frustum_width) or 0.5 * aspect * (top - bottom)
        left, right = float(glcam.frustum_center) - half, float(glcam.frustum_center) + half
        n = self.near
        # Inward normals of the four side planes (through the eye), in camera coordinates x right, y up,
        # z along the view.
        sides = np.array([[n, 0.0, -left], [-n, 0.0, right], [0.0, n, -bottom], [0.0, -n, top]])
        self._sides = sides / np.linalg.norm(sides, axis=1, keepdims=True)
        self._radius = model.geom_rbound * (1.0 + _REL_MARGIN) + _ABS_MARGIN
        self._bounded = np.isin(model.geom_type, _BOUNDED_TYPES) & (model.geom_rbound > 0)

    def outside(self, data: mujoco.MjData) -> np.ndarray:
        """Per geom, whether it is wholly outside the frustum now (positions as mj_kinematics left them)."""
        R = data.cam_xmat[self._cam].reshape(3, 3)  # columns: the camera's x (right), y (up), z (backwards)
        p = (data.geom_xpos - data.cam_xpos[self._cam]) @ R
        p[:, 2] *= -1.0  # depth along the view
        rad = self._radius
        z = p[:, 2]
        out = (z + rad < self.near) | (z - rad > self.far) | np.any(p @ self._sides.T < -rad[:, None], axis=1)
        return out & self._bounded
