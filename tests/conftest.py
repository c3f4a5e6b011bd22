"""Suite-wide setup: choose MuJoCo's headless GL backend before any test module imports mujoco."""

from armsight.sim.gl_backend import ensure_gl_backend

ensure_gl_backend()
