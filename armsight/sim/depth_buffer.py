"""A renderer's offscreen depth buffer without the stencil MuJoCo allocates beside it.

MuJoCo gives its offscreen framebuffer a combined depth-stencil buffer (GL_DEPTH32F_STENCIL8 where float depth
is available). Under llvmpipe that format keeps 8 bytes a pixel, and every depth test and write of a frame goes
through the split layout: about a third of a 640x480 wrist frame's rasterising (4.6 -> 3.2 ms of CPU, measured
in one process, alternating). MuJoCo's classic renderer touches the stencil only to mask reflections, which need
a material with reflectance; without one the stencil test is never enabled, so a depth-only buffer of the same
depth format (the same float32 depths, the same comparisons) gives the same pixels.
"""

from __future__ import annotations

import ctypes

import mujoco
import numpy as np

from armsight.sim.gl_calls import (
    GL_DEPTH24_STENCIL8,
    GL_DEPTH32F_STENCIL8,
    GL_DEPTH_ATTACHMENT,
    GL_DEPTH_COMPONENT24,
    GL_DEPTH_COMPONENT32F,
    GL_DEPTH_STENCIL_ATTACHMENT,
    GL_FRAMEBUFFER,
    GL_FRAMEBUFFER_COMPLETE,
    GL_RENDERBUFFER,
    GL_RENDERBUFFER_INTERNAL_FORMAT,
    gl,
)

# Each depth-stencil format MuJoCo picks and the depth-only format with the same depth bits.
DEPTH_ONLY = {GL_DEPTH32F_STENCIL8: GL_DEPTH_COMPONENT32F, GL_DEPTH24_STENCIL8: GL_DEPTH_COMPONENT24}


def stencil_needed(model: mujoco.MjModel) -> bool:
    """Whether renders of ``model`` can use the stencil: only reflections do, and only a material makes a geom
    reflective."""
    return bool(np.any(model.mat_reflectance > 0))


class DepthOnly:
    """Swaps a ``mujoco.Renderer``'s depth-stencil attachment for a depth-only renderbuffer of the same depth
    format, when nothing in ``model`` can use the stencil and the buffer is single-sampled. ``swapped`` says
    whether it did; :meth:`close` (before the renderer's) deletes the buffer it made."""

    def __init__(self, renderer: mujoco.Renderer, model: mujoco.MjModel) -> None:
        self._r = renderer
        self._rb = 0
        ctx = renderer._mjr_context
        if ctx is None or ctx.offSamples or not ctx.offFBO or stencil_needed(model):
            return
        if renderer._gl_context is not None:
            renderer._gl_context.make_current()
        fmt = ctypes.c_int()
        gl("glBindRenderbuffer")(GL_RENDERBUFFER, ctx.offDepthStencil)
        gl("glGetRenderbufferParameteriv")(GL_RENDERBUFFER, GL_RENDERBUFFER_INTERNAL_FORMAT, ctypes.byref(fmt))
        depth_only = DEPTH_ONLY.get(fmt.value)
        if depth_only is None:
            return
        rb = ctypes.c_uint()
        gl("glGenRenderbuffers")(1, ctypes.byref(rb))
        gl("glBindRenderbuffer")(GL_RENDERBUFFER, rb.value)
        gl("glRenderbufferStorage")(GL_RENDERBUFFER, depth_only, renderer.width, renderer.height)
        attach = gl("glFramebufferRenderbuffer")
        gl("glBindFramebuffer")(GL_FRAMEBUFFER, ctx.offFBO)
        attach(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, 0)
        attach(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb.value)
        if gl("glCheckFramebufferStatus")(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE:
            self._rb = rb.value
        else:  # put MuJoCo's buffer back
            attach(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, 0)
            attach(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, ctx.offDepthStencil)
            gl("glDeleteRenderbuffers")(1, ctypes.byref(rb))
        gl("glBindRenderbuffer")(GL_RENDERBUFFER, 0)
        # The offscreen framebuffer stays bound, as the Renderer's mjr_setBuffer left it: mjr_render draws into
        # whatever is bound.

    @property
    def swapped(self) -> bool:
        return self._rb != 0

    def close(self) -> None:
        if not self._rb:
            return
        r = self._r
        if r._gl_context is not None and r._mjr_context is not None:
            r._gl_context.make_current()
            rb = ctypes.c_uint(self._rb)
            gl("glDeleteRenderbuffers")(1, ctypes.byref(rb))
        self._rb = 0
