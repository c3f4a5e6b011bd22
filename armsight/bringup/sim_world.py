"""The simulated world: the MuJoCo workcell as servo bus, wrist camera and clock."""

from __future__ import annotations

from armsight.bringup.world import World, WorldOptions
from armsight.errors import ConfigError


def open_sim_world(options: WorldOptions) -> World:
    """A :class:`World` on a fresh workcell: the arm at the observation pose, the gripper open.

    The scenario is ``options.scenario`` when given, else the default layout seeded with ``options.seed``.
    """
    from armsight.sim.scenario import ScenarioConfig
    from armsight.sim.workcell import Workcell

    if options.camera is not None:
        raise ConfigError("the simulator has only its own wrist camera; drop --camera", key="--camera",
                          value=options.camera)
    scenario = options.scenario if options.scenario is not None else ScenarioConfig(seed=options.seed)
    if not isinstance(scenario, ScenarioConfig):
        raise ConfigError("scenario must be a ScenarioConfig", key="scenario", value=type(scenario).__name__)
    cell = Workcell(scenario)
    world = World(bus=cell.bus, camera=cell.wrist_camera, clock=cell.clock, camera_info=cell.camera_info,
                  profile=cell.profile, is_sim=True, sim=cell)
    world.on_close.append(cell.close)
    return world
