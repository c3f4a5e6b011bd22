"""The objects the apps look at and pick: the scenario's colour blocks and tag blocks (free bodies), and the
moving target's carrier (a mocap body holding a block or the face billboard).

:func:`block_rgb` is the one place a block's simulated colour comes from.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from armsight.geometry.work_area import WORK_AREA_CENTRE
from armsight.sim.colors import shade_within_thresholds
from armsight.sim.model.mjcf import ModelPart, fmt, yaw_quat
from armsight.sim.scenario import BLOCK_SIZE, COLOR_LABELS, TAG_LABELS, BlockPlacement, tag_id
from armsight.sim.textures import face_image, png_bytes, tag_image

# Colours as MuJoCo rgb; lit top faces render (8-bit OpenCV LAB) near the middle of the vendor thresholds.
BLOCK_RGB = {
    "red": (0.616, 0.204, 0.090),
    "green": (0.169, 0.576, 0.259),
    "blue": (0.208, 0.306, 0.624),
}
TAG_BLOCK_RGB = (0.93, 0.93, 0.93)  # a tag block's body; its tag is printed on the top face
TAG_BLOCK_TAG_SIZE = 0.025
CARRIER_HOME = (WORK_AREA_CENTRE[0], WORK_AREA_CENTRE[1], BLOCK_SIZE / 2)  # a cube resting at the centre
FACE_HOME = (0.33, 0.0, 0.22)
DECAL_THICKNESS = 0.0001  # a printed tag's half thickness


def block_rgb(label: str) -> tuple[float, float, float]:
    """A block's simulated colour (MuJoCo rgb) by its label; a tag block's body is white."""
    return BLOCK_RGB[label] if label in COLOR_LABELS else TAG_BLOCK_RGB


def block_shades(placements: Sequence[BlockPlacement], rng: np.random.Generator) -> dict[str, tuple[float, ...]]:
    """Per colour block (by name) a random shade of its colour that still renders inside the vendor's default
    LAB thresholds."""
    return {p.name: shade_within_thresholds(p.label, block_rgb(p.label), rng)
            for p in placements if p.label in COLOR_LABELS}


def _tag_decal(name: str, label: str, half: float) -> str:
    return (f'<geom name="{name}" class="decal" type="box" size="{half:.6f} {half:.6f} {DECAL_THICKNESS}" '
            f'pos="0 0 {half + DECAL_THICKNESS:.6f}" material="mat_tag{tag_id(label)}"/>')


def _block(p: BlockPlacement, shades: dict[str, tuple[float, ...]]) -> str:
    if p.label in COLOR_LABELS:
        geoms = f'<geom name="{p.name}" class="block" rgba="{fmt(shades.get(p.name, block_rgb(p.label)))} 1"/>'
    else:
        geoms = (f'<geom name="{p.name}" class="block" rgba="{fmt(block_rgb(p.label))} 1"/>'
                 + _tag_decal(f"{p.name}_tag", p.label, BLOCK_SIZE / 2))
    return (f'<body name="{p.name}" pos="{fmt(p.position)}" quat="{fmt(yaw_quat(p.yaw_deg))}">'
            f'<freejoint name="{p.name}_free"/>{geoms}</body>')


def _carrier(target: str) -> str:
    if target == "face":
        # A billboard standing upright, its picture facing world -x (toward the arm) at yaw 0.
        return (f'<body name="carrier" mocap="true" pos="{fmt(FACE_HOME)}">'
                '<geom name="carrier_face" class="decal" type="box" size="0.06 0.07 0.002" '
                'quat="0.5 0.5 -0.5 -0.5" material="mat_face"/></body>')
    h = BLOCK_SIZE / 2
    # Drawn, not simulated: the carrier moves along its script whatever touches it.
    cube = (f'<geom name="carrier_block" class="decal" type="box" size="{h} {h} {h}" '
            f'rgba="{fmt(block_rgb(target))} 1"/>')
    tag = (f'<geom name="carrier_tag" class="decal" type="box" size="{h} {h} {DECAL_THICKNESS}" '
           f'pos="0 0 {h + DECAL_THICKNESS:.6f}" material="mat_tag{tag_id(target)}"/>') if target in TAG_LABELS else ""
    return f'<body name="carrier" mocap="true" pos="{fmt(CARRIER_HOME)}">{cube}{tag}</body>'


def objects(placements: Sequence[BlockPlacement], shades: dict[str, tuple[float, ...]] | None = None,
            moving_target: str | None = None) -> ModelPart:
    """The blocks at their placements (``shades`` overrides colours by block name) and, for a moving target
    ("red" ... "tag3" or "face"), its carrier at home. Home for a block is where it was placed."""
    shades = shades or {}
    h = BLOCK_SIZE / 2
    part = ModelPart("objects")
    part.defaults.append(
        f'<default class="block"><geom type="box" size="{h} {h} {h}" contype="1" conaffinity="1" condim="4" '
        'friction="1.0 0.02 0.0005" density="700" group="0" solref="0.004 1" solimp="0.95 0.99 0.001"/></default>')
    for label in TAG_LABELS:
        k = tag_id(label)
        part.files[f"tag{k}.png"] = png_bytes(tag_image(k, TAG_BLOCK_TAG_SIZE, BLOCK_SIZE))
        part.assets += [f'<texture name="tex_tag{k}" type="2d" file="tag{k}.png"/>',
                        f'<material name="mat_tag{k}" texture="tex_tag{k}" specular="0" shininess="0"/>']
    if moving_target == "face":
        part.files["face.png"] = png_bytes(face_image())
        part.assets += ['<texture name="tex_face" type="2d" file="face.png"/>',
                        '<material name="mat_face" texture="tex_face" specular="0" shininess="0" emission="0.55"/>']
    part.worldbody += [_block(p, shades) for p in placements]
    for p in placements:
        part.key_qpos += [*map(float, p.position), *yaw_quat(p.yaw_deg)]
    if moving_target is not None:
        part.worldbody.append(_carrier(moving_target))
    return part
