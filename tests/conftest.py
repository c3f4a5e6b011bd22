"""Suite-wide setup.

- MuJoCo's headless GL backend is chosen before any test module imports mujoco.
- Under CI (``CI`` set) hypothesis runs derandomized and without its example database, so a CI run is
  repeatable; locally it explores new examples on every run.
"""

import os

from hypothesis import settings

from armsight.sim.gl_backend import ensure_gl_backend

ensure_gl_backend()

settings.register_profile("ci", derandomize=True, database=None, deadline=None)
if os.environ.get("CI"):
    settings.load_profile("ci")
