"""The simulated world: the MuJoCo workcell as servo bus, wrist camera and clock.

Every workcell armsight opens is opened here: :func:`open_sim_world` for the apps, :func:`open_workcell`
for the commands, benchmarks and calibrations that drive the simulator itself (posing the arm, rendering,
reading ground truth).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from armsight.bringup.world import World, WorldOptions
from armsight.errors import ConfigError

if TYPE_CHECKING:
    from armsight.robot.profile import RobotProfile
    from armsight.sim.realism import Errors
    from armsight.sim.scenario import ScenarioConfig
    from armsight.sim.workcell import Workcell


def open_workcell(scenario: ScenarioConfig, profile: RobotProfile, errors: Errors | None = None) -> Workcell:
    """A fresh workcell laid out as ``scenario`` says (the arm at the observation pose); the caller closes it
    (it is a context manager). ``errors`` (armsight.sim.realism) overrides the draw of the scenario's realism
    level."""
    from armsight.sim.workcell import Workcell

    return Workcell(scenario, profile, errors)


def open_sim_world(options: WorldOptions) -> World:
    """A :class:`World` on a fresh workcell: the arm at the observation pose, the gripper open.

    The scenario is ``options.scenario`` when given, else the default layout seeded with ``options.seed``.
    With ``options.camera_info`` (a camera_info YAML, e.g. from ``calibrate intrinsics``) the world and its frames
    carry that camera, as a real camera's do; the renders stay the simulator's true camera.
    """
    from armsight.sim.scenario import ScenarioConfig

    if options.camera is not None:
        raise ConfigError("the simulator has only its own wrist camera; drop --camera", key="--camera",
                          value=options.camera)
    scenario = options.scenario if options.scenario is not None else ScenarioConfig(seed=options.seed,
                                                                                   realism=options.realism)
    if not isinstance(scenario, ScenarioConfig):
        raise ConfigError("scenario must be a ScenarioConfig", key="scenario", value=type(scenario).__name__)
    info = None
    if options.camera_info is not None:
        from armsight.config.camera_info_file import load_camera_info

        info = load_camera_info(options.camera_info)  # before the workcell: a bad file leaves nothing open
    cell = open_workcell(scenario, options.profile)
    if info is not None:
        if (info.width, info.height) != (cell.camera_info.width, cell.camera_info.height):
            cell.close()
            raise ConfigError(f"the simulated camera is {cell.camera_info.width}x{cell.camera_info.height}",
                              file=str(options.camera_info), key="image_width/image_height",
                              value=(info.width, info.height))
        cell.camera_info = info
    world = World(bus=cell.bus, camera=cell.wrist_camera, clock=cell.clock, camera_info=cell.camera_info,
                  profile=cell.profile, is_sim=True, sim=cell)
    world.on_close.append(cell.close)
    return world
