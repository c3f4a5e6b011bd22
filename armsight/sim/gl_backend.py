"""Picks MuJoCo's headless OpenGL backend before mujoco is imported: EGL first, OSMesa as the fallback.

MuJoCo reads ``MUJOCO_GL`` once, when it is first imported, and a backend that fails can take the process
down with it; so each candidate is probed once in a child process, and the first that renders is exported.
"""

from __future__ import annotations

import os
import subprocess
import sys

from armsight.errors import DeviceError

CANDIDATES = ("egl", "osmesa")
DEBIAN_PACKAGES = ("libegl1", "libgl1-mesa-dri", "libosmesa6")

_PROBE = (
    "import mujoco\n"
    "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"1 1 .1\" type=\"plane\"/>"
    "</worldbody></mujoco>')\n"
    "r = mujoco.Renderer(m, 8, 8)\n"
    "d = mujoco.MjData(m)\n"
    "r.update_scene(d)\n"
    "r.render()\n"
    "r.close()\n"
)

_chosen: str | None = None


def check_renderable() -> None:
    """Raise a clear error when mujoco was imported before a headless backend could be chosen."""
    if ensure_gl_backend() == "glfw" and not os.environ.get("DISPLAY"):
        raise DeviceError("mujoco was imported before armsight.sim chose a headless GL backend and there is no "
                          "display; set MUJOCO_GL=egl (or osmesa) or import armsight.sim.workcell first")


def probe(backend: str, timeout_s: float = 60.0) -> bool:
    """Whether a fresh process can render one tiny frame with this backend."""
    env = dict(os.environ, MUJOCO_GL=backend)
    # mujoco derives PyOpenGL's platform from MUJOCO_GL when this is unset; a stale one would mismatch.
    env.pop("PYOPENGL_PLATFORM", None)
    try:
        res = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, timeout=timeout_s)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return res.returncode == 0


def ensure_gl_backend() -> str:
    """Export a working ``MUJOCO_GL`` (honouring one the user set, if it works) and return its name.

    Must run before ``import mujoco`` in this process; later calls return the cached choice.
    """
    global _chosen
    if _chosen is not None:
        return _chosen
    if "mujoco" in sys.modules:
        # mujoco fixed its GL platform when it was imported; nothing can be changed now. Without MUJOCO_GL
        # it went for GLFW, which needs a display: rendering will fail then, so say why up front.
        _chosen = os.environ.get("MUJOCO_GL", "glfw")
        return _chosen
    requested = os.environ.get("MUJOCO_GL")
    order = ([requested] if requested else []) + [c for c in CANDIDATES if c != requested]
    for backend in order:
        if probe(backend):
            os.environ["MUJOCO_GL"] = backend
            os.environ.pop("PYOPENGL_PLATFORM", None)
            _chosen = backend
            return backend
    raise DeviceError(
        "no headless OpenGL for MuJoCo: neither EGL nor OSMesa could render; install the Debian packages "
        + " ".join(DEBIAN_PACKAGES) + " (apt-get install -y " + " ".join(DEBIAN_PACKAGES) + ")")
