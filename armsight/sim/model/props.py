"""Props: things in the scene that are neither arm, arena nor something to pick: the posable chessboard plate
(intrinsic calibration) and the distractors of the realistic levels (a yellow cylinder, a grey sphere, a sheet
of paper: on the table, never blocks)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from armsight.sim.model.mjcf import ModelPart, fmt, quat_from_R, yaw_quat
from armsight.sim.realism import Distractor
from armsight.sim.textures import chessboard_image, png_bytes

# The chessboard plate: its frame is OpenCV's board frame (origin at the first inner corner, x along a row of
# corners, y down the columns, z into the plate, away from its printed face). At home it stands upright in
# front of the arm, face toward world -x, out of the observation pose's view.
CHESSBOARD_MARGIN_SQUARES = 1.0
CHESSBOARD_THICKNESS = 0.002
CHESSBOARD_HOME = (0.5, 0.1, 0.35)
CHESSBOARD_HOME_R = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
CHESSBOARD_MAX_TEXELS = 4096  # texture edge


def chessboard(pattern: tuple[int, int], square: float) -> ModelPart:
    """A mocap body ``chessboard`` (frame: the board frame, see CHESSBOARD_HOME) holding the printed plate of
    ``pattern`` (inner corners cols, rows) with ``square`` (m) squares."""
    cols, rows = pattern
    m = CHESSBOARD_MARGIN_SQUARES
    across = max(cols + 1 + 2 * m, rows + 1 + 2 * m)
    texels = 128
    while texels > 8 and texels * across > CHESSBOARD_MAX_TEXELS:
        texels //= 2
    part = ModelPart("chessboard")
    part.files["chessboard.png"] = png_bytes(chessboard_image(cols, rows, m, texels))
    # Emission keeps a plate that faces away from the key light readable, as a lit sheet of paper would be.
    part.assets += ['<texture name="tex_chessboard" type="2d" file="chessboard.png"/>',
                    '<material name="mat_chessboard" texture="tex_chessboard" specular="0" shininess="0" '
                    'emission="0.45"/>']
    hx, hy = (cols + 1 + 2 * m) * square / 2, (rows + 1 + 2 * m) * square / 2
    centre = ((cols - 1) * square / 2, (rows - 1) * square / 2, CHESSBOARD_THICKNESS / 2)
    # The box's +z face carries the texture upright (image columns along local +x, rows along local -y):
    # turned half a turn about x, local +z faces the camera (board -z) and image rows run along board +y.
    quat = quat_from_R(CHESSBOARD_HOME_R)
    part.worldbody.append(
        f'<body name="chessboard" mocap="true" pos="{fmt(CHESSBOARD_HOME)}" quat="{fmt(quat)}">'
        f'<geom name="chessboard_plate" class="decal" type="box" size="{hx:.9g} {hy:.9g} '
        f'{CHESSBOARD_THICKNESS / 2:.9g}" pos="{fmt(centre)}" quat="0 1 0 0" material="mat_chessboard"/></body>')
    return part


def distractors(items: Sequence[Distractor]) -> ModelPart:
    """Fixed things on the table that are not blocks; the solid ones collide (the arm can hit them), a paper
    sheet is drawn only."""
    part = ModelPart("distractors")
    for d in items:
        solid = d.kind != "sheet"
        kind = "box" if d.kind == "sheet" else d.kind
        contact = 'contype="1" conaffinity="1" group="0"' if solid else 'class="decal"'
        part.worldbody.append(f'<geom name="{d.name}" type="{kind}" size="{fmt(d.size)}" pos="{fmt(d.position)}" '
                              f'quat="{fmt(yaw_quat(d.yaw_deg))}" rgba="{fmt(d.rgb)} 1" {contact}/>')
    return part
