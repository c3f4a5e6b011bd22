"""A rendered frame read back as BGR in the framebuffer's own pixel format.

``mujoco.Renderer.render`` asks ``mjr_readPixels`` for GL_RGB, which llvmpipe converts pixel by pixel from its
RGBA framebuffer, then flips the rows in place through a temporary, and the workcell swapped the channels after
that: about 1 ms of a 640x480 frame's 6 (measured on the calling thread). Reading GL_RGBA (the implementation's
own read format: rows copied as they are) and letting OpenCV drop alpha, swap to BGR and flip the rows gives
the same bytes in about a quarter of the time. Buffers with multisampling need MuJoCo's resolve first and keep
its path.
"""

from __future__ import annotations

import cv2
import mujoco
import numpy as np

from armsight.sim.gl_calls import GL_COLOR_ATTACHMENT0, GL_READ_FRAMEBUFFER, GL_RGBA, GL_UNSIGNED_BYTE, gl


class ColourReader:
    """Renders a ``mujoco.Renderer``'s scene (as its last ``update_scene`` left it) and returns the colour
    image as BGR uint8, top row first, in a new array per frame (the frames handed out are never rewritten)."""

    def __init__(self, renderer: mujoco.Renderer) -> None:
        self._r = renderer
        self._rgba = np.empty((renderer.height, renderer.width, 4), np.uint8)

    def render(self) -> np.ndarray:
        r = self._r
        ctx = r._mjr_context
        if ctx is None:
            raise RuntimeError("render cannot be called after close")
        if r._gl_context is not None:
            r._gl_context.make_current()
        mujoco.mjr_render(r._rect, r.scene, ctx)
        if ctx.offSamples:
            rgb = np.empty((r.height, r.width, 3), np.uint8)
            mujoco.mjr_readPixels(rgb, None, r._rect, ctx)
            return cv2.flip(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), 0)
        gl("glBindFramebuffer")(GL_READ_FRAMEBUFFER, ctx.offFBO)
        gl("glReadBuffer")(GL_COLOR_ATTACHMENT0)
        gl("glReadPixels")(0, 0, r.width, r.height, GL_RGBA, GL_UNSIGNED_BYTE, self._rgba.ctypes.data)
        bgr = cv2.cvtColor(self._rgba, cv2.COLOR_RGBA2BGR)
        cv2.flip(bgr, 0, bgr)  # GL's first row is the image's bottom one
        return bgr
