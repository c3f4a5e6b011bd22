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
        near, far = float(glcam.frustum_near), float(glcam.frustum_far)
        if glcam.orthographic or near <= 0:
            raise ValueError("frustum culling needs a perspective camera")
        bottom, top = float(glcam.frustum_bottom), float(glcam.frustum_top)
        # mjr_render's half width: the camera's own, else the viewport's aspect applied to the height.
        half = float(glcam.frustum_width) or 0.5 * aspect * (top - bottom)
        left, right = float(glcam.frustum_center) - half, float(glcam.frustum_center) + half
        # The six planes as inward normals and offsets in the camera's frame (x right, y up, z backwards, as
        # MuJoCo's cam_xmat has it): the four sides through the eye, then the near and far planes.
        planes = np.array([[near, 0.0, left], [-near, 0.0, -right], [0.0, near, bottom], [0.0, -near, -top],
                           [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
        planes[:4] /= np.linalg.norm(planes[:4], axis=1, keepdims=True)
        self._planes_cam = planes
        self._offsets_cam = np.array([0.0, 0.0, 0.0, 0.0, -near, far])
        self._radius = (model.geom_rbound * (1.0 + _REL_MARGIN) + _ABS_MARGIN)[:, None]
        self._bounded = np.isin(model.geom_type, _BOUNDED_TYPES) & (model.geom_rbound > 0)

    def outside(self, data: mujoco.MjData) -> np.ndarray:
        """Per geom, whether it is wholly outside the frustum now (positions as mj_kinematics left them)."""
        R = data.cam_xmat[self._cam].reshape(3, 3)
        # The planes turned into the world: a point p is inside plane k when n_k . R^T (p - eye) + o_k >= 0.
        normals = self._planes_cam @ R.T
        offsets = self._offsets_cam - normals @ data.cam_xpos[self._cam]
        dist = data.geom_xpos @ normals.T
        dist += offsets
        return (dist < -self._radius).any(axis=1) & self._bounded
