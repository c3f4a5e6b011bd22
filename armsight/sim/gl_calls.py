"""The few GL entry points the simulator calls itself, through ctypes on the GL library MuJoCo's context glue
already loaded (PyOpenGL's platform for MUJOCO_GL: libOpenGL under EGL, libOSMesa under OSMesa).

PyOpenGL's own GL module would add 10 MB to every process that renders, for a handful of calls.
"""

from __future__ import annotations

import ctypes
from typing import Any

# GL enums (GL/glcorearb.h).
GL_FRAMEBUFFER = 0x8D40
GL_READ_FRAMEBUFFER = 0x8CA8
GL_RENDERBUFFER = 0x8D41
GL_COLOR_ATTACHMENT0 = 0x8CE0
GL_DEPTH_ATTACHMENT = 0x8D00
GL_DEPTH_STENCIL_ATTACHMENT = 0x821A
GL_FRAMEBUFFER_COMPLETE = 0x8CD5
GL_RENDERBUFFER_INTERNAL_FORMAT = 0x8D44
GL_DEPTH24_STENCIL8 = 0x88F0
GL_DEPTH32F_STENCIL8 = 0x8CAD
GL_DEPTH_COMPONENT24 = 0x81A6
GL_DEPTH_COMPONENT32F = 0x8CAC
GL_RGBA = 0x1908
GL_UNSIGNED_BYTE = 0x1401

_U, _I, _P = ctypes.c_uint, ctypes.c_int, ctypes.c_void_p
_SIGNATURES: dict[str, tuple[Any, list[Any]]] = {
    "glBindFramebuffer": (None, [_U, _U]),
    "glReadBuffer": (None, [_U]),
    "glReadPixels": (None, [_I, _I, _I, _I, _U, _U, _P]),
    "glBindRenderbuffer": (None, [_U, _U]),
    "glGenRenderbuffers": (None, [_I, ctypes.POINTER(_U)]),
    "glDeleteRenderbuffers": (None, [_I, ctypes.POINTER(_U)]),
    "glRenderbufferStorage": (None, [_U, _U, _I, _I]),
    "glGetRenderbufferParameteriv": (None, [_U, _U, ctypes.POINTER(_I)]),
    "glFramebufferRenderbuffer": (None, [_U, _U, _U, _U]),
    "glCheckFramebufferStatus": (_U, [_U]),
}
_loaded: dict[str, Any] = {}


def gl(name: str) -> Any:
    """The GL function ``name`` (one of the few declared here), with its argument and return types set."""
    f = _loaded.get(name)
    if f is None:
        from OpenGL.platform import PLATFORM

        restype, argtypes = _SIGNATURES[name]
        f = getattr(PLATFORM.GL, name)
        f.argtypes, f.restype = argtypes, restype
        _loaded[name] = f
    return f
