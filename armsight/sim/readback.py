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

# GL enums (GL/glcorearb.h).
_GL_READ_FRAMEBUFFER, _GL_COLOR_ATTACHMENT0, _GL_RGBA, _GL_UNSIGNED_BYTE = 0x8CA8, 0x8CE0, 0x1908, 0x1401
_calls = None


def _gl_calls():  # type: ignore[no-untyped-def]
    """glBindFramebuffer, glReadBuffer, glReadPixels from the GL library MuJoCo's context glue already loaded
    (PyOpenGL's platform for MUJOCO_GL: libOpenGL under EGL, libOSMesa under OSMesa), called through ctypes:
    PyOpenGL's own GL module would add 10 MB to every process that renders."""
    global _calls
    if _calls is None:
        import ctypes

        from OpenGL.platform import PLATFORM

        lib = PLATFORM.GL
        bind, read_buffer, read_pixels = lib.glBindFramebuffer, lib.glReadBuffer, lib.glReadPixels
        bind.argtypes, bind.restype = [ctypes.c_uint, ctypes.c_uint], None
        read_buffer.argtypes, read_buffer.restype = [ctypes.c_uint], None
        read_pixels.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_uint,
                                ctypes.c_uint, ctypes.c_void_p]
        read_pixels.restype = None
        _calls = (bind, read_buffer, read_pixels)
    return _calls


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
        bind, read_buffer, read_pixels = _gl_calls()
        bind(_GL_READ_FRAMEBUFFER, ctx.offFBO)
        read_buffer(_GL_COLOR_ATTACHMENT0)
        read_pixels(0, 0, r.width, r.height, _GL_RGBA, _GL_UNSIGNED_BYTE, self._rgba.ctypes.data)
        bgr = cv2.cvtColor(self._rgba, cv2.COLOR_RGBA2BGR)
        cv2.flip(bgr, 0, bgr)  # GL's first row is the image's bottom one
        return bgr
