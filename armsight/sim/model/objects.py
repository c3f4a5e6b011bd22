"""The objects the apps look at and pick: the scenario's colour blocks and tag blocks (free bodies), and the
moving target's carrier (a mocap body holding a block or the face billboard).

:func:`block_rgb` is the one place a block's simulated colour comes from.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from armsight.config.catalogue import Catalogue
from armsight.geometry.work_area import WORK_AREA_CENTRE
from armsight.sim.colors import real_shade, shade_within_thresholds
from armsight.sim.model.mjcf import ModelPart, fmt, yaw_quat
from armsight.sim.scenario import FACE, BlockPlacement, tag_id
from armsight.sim.textures import face_image, png_bytes, tag_image

TAG_BLOCK_TAG_SIZE = 0.025
FACE_HOME = (0.33, 0.0, 0.22)
DECAL_THICKNESS = 0.0001  # a printed tag's half thickness


def carrier_home(cat: Catalogue) -> tuple[float, float, float]:
    """Where the carrier rests: a cube at the work area's centre."""
    return (WORK_AREA_CENTRE[0], WORK_AREA_CENTRE[1], cat.block_size / 2)


def block_rgb(label: str, cat: Catalogue) -> tuple[float, float, float]:
    """A block's simulated colour (MuJoCo rgb): the catalogue's (a tag block's body; its tag is printed on top)."""
    return cat[label].sim_rgb


def block_shades(placements: Sequence[BlockPlacement], rng: np.random.Generator,
                 cat: Catalogue, real_spread: float = 0.0) -> dict[str, tuple[float, ...]]:
    """Per colour block (by name) a random shade of its colour: one that still renders inside its LAB
    thresholds, or with ``real_spread`` one from the spread real blocks have (not clipped)."""
    if real_spread > 0:
        return {p.name: real_shade(block_rgb(p.label, cat), rng, real_spread) for p in placements
                if not cat[p.label].is_tag}
    return {p.name: shade_within_thresholds(cat.lab_range(p.label), block_rgb(p.label, cat), rng)
            for p in placements if not cat[p.label].is_tag}


def _tag_decal(name: str, label: str, half: float, cat: Catalogue) -> str:
    return (f'<geom name="{name}" class="decal" type="box" size="{half:.6f} {half:.6f} {DECAL_THICKNESS}" '
            f'pos="0 0 {half + DECAL_THICKNESS:.6f}" material="mat_tag{tag_id(label, cat)}"/>')


def _block(p: BlockPlacement, shades: dict[str, tuple[float, ...]], cat: Catalogue) -> str:
    if not cat[p.label].is_tag:
        geoms = f'<geom name="{p.name}" class="block" rgba="{fmt(shades.get(p.name, block_rgb(p.label, cat)))} 1"/>'
    else:
        geoms = (f'<geom name="{p.name}" class="block" rgba="{fmt(block_rgb(p.label, cat))} 1"/>'
                 + _tag_decal(f"{p.name}_tag", p.label, cat.block_size / 2, cat))
    return (f'<body name="{p.name}" pos="{fmt(p.position)}" quat="{fmt(yaw_quat(p.yaw_deg))}">'
            f'<freejoint name="{p.name}_free"/>{geoms}</body>')


def _carrier(target: str, cat: Catalogue) -> str:
    if target == FACE:
        # A billboard standing upright, its picture facing world -x (toward the arm) at yaw 0.
        return (f'<body name="carrier" mocap="true" pos="{fmt(FACE_HOME)}">'
                '<geom name="carrier_face" class="decal" type="box" size="0.06 0.07 0.002" '
                'quat="0.5 0.5 -0.5 -0.5" material="mat_face"/></body>')
    h = cat.block_size / 2
    # Drawn, not simulated: the carrier moves along its script whatever touches it.
    cube = (f'<geom name="carrier_block" class="decal" type="box" size="{h} {h} {h}" '
            f'rgba="{fmt(block_rgb(target, cat))} 1"/>')
    tag = (f'<geom name="carrier_tag" class="decal" type="box" size="{h} {h} {DECAL_THICKNESS}" '
           f'pos="0 0 {h + DECAL_THICKNESS:.6f}" material="mat_tag{tag_id(target, cat)}"/>'
           if cat[target].is_tag else "")
    return f'<body name="carrier" mocap="true" pos="{fmt(carrier_home(cat))}">{cube}{tag}</body>'


def objects(placements: Sequence[BlockPlacement], cat: Catalogue, shades: dict[str, tuple[float, ...]] | None = None,
            moving_target: str | None = None) -> ModelPart:
    """The blocks at their placements (``shades`` overrides colours by block name) and, for a moving target
    (a catalogue label or "face"), its carrier at home. Home for a block is where it was placed."""
    shades = shades or {}
    h = cat.block_size / 2
    part = ModelPart("objects")
    part.defaults.append(
        f'<default class="block"><geom type="box" size="{h} {h} {h}" contype="1" conaffinity="1" condim="4" '
        'friction="1.0 0.02 0.0005" density="700" group="0" solref="0.004 1" solimp="0.95 0.99 0.001"/></default>')
    for label in cat.tag_labels:
        k = tag_id(label, cat)
        part.files[f"tag{k}.png"] = png_bytes(tag_image(k, TAG_BLOCK_TAG_SIZE, cat.block_size))
        part.assets += [f'<texture name="tex_tag{k}" type="2d" file="tag{k}.png"/>',
                        f'<material name="mat_tag{k}" texture="tex_tag{k}" specular="0" shininess="0"/>']
    if moving_target == FACE:
        part.files["face.png"] = png_bytes(face_image())
        part.assets += ['<texture name="tex_face" type="2d" file="face.png"/>',
                        '<material name="mat_face" texture="tex_face" specular="0" shininess="0" emission="0.55"/>']
    part.worldbody += [_block(p, shades, cat) for p in placements]
    for p in placements:
        part.key_qpos += [*map(float, p.position), *yaw_quat(p.yaw_deg)]
    if moving_target is not None:
        part.worldbody.append(_carrier(moving_target, cat))
    return part
