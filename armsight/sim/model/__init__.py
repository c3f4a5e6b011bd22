"""The workcell's MJCF, composed from parts built from the robot profile and a scenario (never a hand-edited
copy): :mod:`.arena` (table, sheet, zones, lights, overview camera), :mod:`.arm` (links, joints, actuators, wrist
camera, gripper), :mod:`.objects` (blocks, tag blocks, the moving target's carrier), :mod:`.props` (the
chessboard plate), composed by :mod:`.scene`.

Geom groups: 0 the table and what lies on it, 1 the arm's links, 2 the gripper (hidden from the wrist
camera), 4 the tool site, 5 hidden from every camera. Building a model never imports mujoco.
"""

from __future__ import annotations

from armsight.sim.model.camera import CX, CY, FX, FY, HEIGHT, WIDTH
from armsight.sim.model.objects import FACE_HOME, block_rgb
from armsight.sim.model.scene import BuiltModel, compose, scenario_model

__all__ = ["CX", "CY", "FACE_HOME", "FX", "FY", "HEIGHT", "WIDTH", "BuiltModel", "block_rgb", "compose",
           "scenario_model"]
