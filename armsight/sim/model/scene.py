"""The scene: the arena, the arm, the objects and the props composed into one MJCF, with the physics and
rendering settings stated once and a ``home`` keyframe (the arm at the observation pose, gripper open, every
block where the scenario placed it)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from armsight.errors import ConfigError
from armsight.robot.profile import RobotProfile
from armsight.sim.model.arena import Lighting, arena
from armsight.sim.model.arm import arm
from armsight.sim.model.mjcf import ModelPart, fmt, lines
from armsight.sim.model.objects import block_shades, objects
from armsight.sim.model.props import chessboard, distractors
from armsight.sim.realism import Errors
from armsight.sim.scenario import BlockPlacement, ScenarioConfig

MODEL_NAME = "jetarm_workcell"
HOME_KEY = "home"
TIMESTEP = 0.002
OFFSCREEN_MIN = (1024, 768)  # room for the overview camera's larger renders
# Classes any part may use. The root default makes every geom contact-free; a part's class that collides says so.
COMMON_DEFAULTS = [
    # rgba at MuJoCo's own default, so that a decal's material colour shows
    '<default class="decal"><geom group="0" contype="0" conaffinity="0" mass="0.0001" rgba="0.5 0.5 0.5 1"/>'
    '</default>',
]


@dataclass
class BuiltModel:
    xml: str
    assets: dict[str, bytes] = field(default_factory=dict)  # the files the MJCF names, by file name


def _files(parts: Sequence[ModelPart]) -> dict[str, bytes]:
    out: dict[str, bytes] = {}
    for p in parts:
        for name, data in p.files.items():
            if out.get(name, data) != data:
                raise ConfigError(f"two model parts write different files of one name ({p.name})", key="asset",
                                  value=name)
            out[name] = data
    return out


def compose(parts: Sequence[ModelPart], name: str = MODEL_NAME) -> BuiltModel:
    """One MJCF from the parts: each section holds the parts' lines in the parts' order."""
    def section(attr: str, indent: int) -> str:
        return lines([s for p in parts for s in getattr(p, attr)], indent)

    off_w = max(OFFSCREEN_MIN[0], *(p.offscreen[0] for p in parts))
    off_h = max(OFFSCREEN_MIN[1], *(p.offscreen[1] for p in parts))
    qpos = [v for p in parts for v in p.key_qpos]
    act = [v for p in parts for v in p.key_act]
    key = f'<key name="{HOME_KEY}" qpos="{fmt(qpos)}"' + (f' act="{fmt(act)}"' if act else "") + "/>"
    contact = section("contact", 4)
    xml = f"""<mujoco model="{name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" integrator="implicitfast" cone="elliptic" impratio="20">
    <!-- blocks at rest sleep, so six of them cost nothing until something touches them -->
    <flag sleep="enable"/>
  </option>
  <size memory="8M"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="{off_w}" offheight="{off_h}"/>
    <map znear="0.01" zfar="20"/>
{section("visual", 4)}
  </visual>
  <statistic center="0.12 0.05 0.08" extent="0.6"/>
  <default>
    <geom contype="0" conaffinity="0"/>
{section("defaults", 4)}
{lines(COMMON_DEFAULTS, 4)}
  </default>
  <asset>
{section("assets", 4)}
  </asset>
  <worldbody>
{section("worldbody", 4)}
  </worldbody>
""" + (f"  <contact>\n{contact}\n  </contact>\n" if contact else "") + f"""  <actuator>
{section("actuators", 4)}
  </actuator>
  <keyframe>
    {key}
  </keyframe>
</mujoco>
"""
    return BuiltModel(xml=xml, assets=_files(parts))


def scenario_parts(scenario: ScenarioConfig, profile: RobotProfile, placements: Sequence[BlockPlacement],
                   wide_canvas: tuple[int, int] | None = None, errors: Errors | None = None,
                   K: np.ndarray | None = None) -> list[ModelPart]:
    """The parts of the scene a scenario gives, with its shade and light variation drawn from its seed.

    With ``errors`` (a realistic level's draw, armsight.sim.realism) the arm is the true one (its link lengths
    and camera mount; ``K`` the true camera's intrinsics), the light has the drawn level and colour, shades the
    real spread, the table its texture and the distractors are on it. ``profile`` is always the nominal one."""
    real = errors is not None and not errors.nominal
    look = errors.look if real else None
    rng = np.random.default_rng([scenario.seed, 1])
    cat = scenario.cat
    if scenario.shade_variation or real:
        shades = block_shades(placements, rng, cat, real_spread=look.shade_spread if look else 0.0)
    else:
        shades = {}
    lighting = Lighting().varied(rng, move=real) if scenario.light_variation else Lighting()
    if look is not None:
        lighting = lighting.scaled(look.light_intensity, look.light_rgb)
    parts = [arena(lighting, cat.place_positions, calibration_tag=scenario.calibration_tag,
                   overview_camera=scenario.overview_camera,
                   table_texture_seed=scenario.seed if look and look.textured_table else None),
             arm(errors.robot.true_profile(profile) if real else profile, wide_canvas=wide_canvas, K=K),
             objects(placements, cat, shades, moving_target=scenario.moving_target)]
    if scenario.chessboard:
        parts.append(chessboard(tuple(scenario.chessboard_pattern), scenario.chessboard_square))
    if look is not None and look.distractors:
        parts.append(distractors(look.distractors))
    return parts


def scenario_model(scenario: ScenarioConfig, profile: RobotProfile, placements: Sequence[BlockPlacement],
                   wide_canvas: tuple[int, int] | None = None, errors: Errors | None = None,
                   K: np.ndarray | None = None) -> BuiltModel:
    """The MJCF of the scene a scenario gives (``placements`` its block layout; ``wide_canvas`` the wide wrist
    render lens distortion needs; ``errors`` and ``K`` as for :func:`scenario_parts`)."""
    return compose(scenario_parts(scenario, profile, placements, wide_canvas, errors, K))
