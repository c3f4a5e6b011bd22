"""The simulated JetArm workcell (MuJoCo): model, bus servos, cameras, scenarios and ground truth.

Importing this package does not import mujoco; :mod:`armsight.sim.workcell` does (after choosing the GL
backend).
"""

from __future__ import annotations

# The calibration tag lying at the work-area centre (tag36h11), and its black-square size in metres.
CALIBRATION_TAG_ID = 100
CALIBRATION_TAG_SIZE = 0.05

__all__ = ["CALIBRATION_TAG_ID", "CALIBRATION_TAG_SIZE"]
