"""The arena: the table, the sheet on it (black border, white work area, place-zone outlines, the calibration
tag), the backdrop and sky, the lights and the overview camera."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from armsight.geometry.work_area import WORK_AREA_BORDER, WORK_AREA_CENTRE, WORK_AREA_SIZE
from armsight.sim import CALIBRATION_TAG_ID, CALIBRATION_TAG_SIZE
from armsight.sim.model.mjcf import ModelPart, fmt, look_at_xyaxes
from armsight.sim.textures import png_bytes, tag_image

TABLE_RGB = (0.435, 0.337, 0.216)
TABLE_TOP = 0.0
HIDDEN_GROUP = 5  # no camera renders this geom group
CALIBRATION_TAG_Z = 0.0006  # height of the calibration tag's printed face above the table
CALIBRATION_TAG_FACE = CALIBRATION_TAG_SIZE + 0.02  # the tag's black square and its white margin
PLACE_ZONE_SIZE = 0.04
PLACE_ZONE_LINE = 0.003

# Light: one spot key light from the front right plus ambient, so a lit table falls off gently (about
# 10 %) across the work area instead of being uniformly bright.
KEY_LIGHT_POS = (0.32, -0.30, 0.40)
KEY_LIGHT_TARGET = (0.16, 0.01, 0.0)
KEY_DIFFUSE = 0.72
AMBIENT = 0.44  # the headlight's, which lights everything alike (a spot's ambient stops at its cone)
# The scenario's light variation: the key light's intensity and the ambient (see Lighting.varied).
KEY_DIFFUSE_FACTORS = (0.8, 1.12)
KEY_SHIFT_M = 0.06
AMBIENT_FACTORS = (0.9, 1.08)
# The overview camera: in front of the arm and to its right, seeing the arm, the work area and the zones.
OVERVIEW_POS = (0.50, -0.40, 0.42)
OVERVIEW_TARGET = (0.10, 0.06, 0.06)
OVERVIEW_FOVY_DEG = 50


def _unit(v: np.ndarray) -> tuple[float, float, float]:
    v = np.asarray(v, dtype=float)
    return tuple(float(x) for x in v / np.linalg.norm(v))


@dataclass(frozen=True)
class Lighting:
    """The key light (a spot) and the headlight's ambient, which lights everything alike."""

    key_pos: tuple[float, float, float] = KEY_LIGHT_POS
    key_dir: tuple[float, float, float] = _unit(np.subtract(KEY_LIGHT_TARGET, KEY_LIGHT_POS))
    key_diffuse: float = KEY_DIFFUSE
    ambient: float = AMBIENT
    rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)  # the lights' colour (a colour temperature), mean 1

    def varied(self, rng: np.random.Generator, move: bool = False) -> Lighting:
        """This lighting with the key light dimmed or brightened and (with ``move``) moved, and the ambient
        scaled."""
        k = float(rng.uniform(*KEY_DIFFUSE_FACTORS))
        # A move of the key light is drawn but was never applied at nominal realism: the variation used to move
        # the compiled model's light, and MuJoCo places a world-body light once, when the data is made, so the
        # move never showed. Drawn still, so the ambient's draw and every varied scene stay what they were;
        # the realistic levels apply it (in the MJCF, where it shows).
        shift = rng.uniform(-KEY_SHIFT_M, KEY_SHIFT_M, size=3)
        amb = float(rng.uniform(*AMBIENT_FACTORS))
        if move:
            return replace(self, key_pos=tuple(float(v) for v in np.add(self.key_pos, shift)),
                           key_diffuse=self.key_diffuse * k, ambient=self.ambient * amb)
        # Scaled in float32, the precision MuJoCo keeps light colours in, so the value written is the one rendered.
        return replace(self, key_diffuse=float(np.float32(self.key_diffuse) * np.float32(k)),
                       ambient=float(np.float32(self.ambient) * np.float32(amb)))


    def scaled(self, intensity: float, rgb: tuple[float, float, float]) -> Lighting:
        """This lighting ``intensity`` times as bright, in the colour ``rgb``."""
        return replace(self, key_diffuse=self.key_diffuse * intensity, ambient=self.ambient * intensity, rgb=rgb)

    def _colour(self, level: float) -> list[float]:
        return [level * c for c in self.rgb] if self.rgb != (1.0, 1.0, 1.0) else [level] * 3


def table_texture(seed: int, size: int = 512) -> np.ndarray:
    """A wood-like table top (BGR): grain along one axis, a few darker streaks and knots, around TABLE_RGB."""
    rng = np.random.default_rng([seed, 15])
    y = np.linspace(0.0, 1.0, size)[:, None]
    x = np.linspace(0.0, 1.0, size)[None, :]
    warp = 0.02 * np.sin(2 * np.pi * (x * rng.uniform(1, 3) + rng.uniform()))
    grain = np.sin(2 * np.pi * (y + warp) * rng.uniform(35, 60)) * 0.5 + 0.5
    streaks = np.zeros_like(grain)
    for _ in range(6):
        streaks += np.exp(-((y + warp - rng.uniform()) / rng.uniform(0.005, 0.02)) ** 2)
    for _ in range(3):
        kx, ky, r = rng.uniform(), rng.uniform(), rng.uniform(0.01, 0.03)
        streaks += 0.8 * np.exp(-(((x - kx) ** 2 + (y - ky) ** 2) / r ** 2))
    shade = 0.85 + 0.18 * grain - 0.25 * np.clip(streaks, 0, 1) + rng.normal(0, 0.02, size=(size, size))
    rgb = np.clip(np.asarray(TABLE_RGB)[None, None, :] * shade[..., None], 0, 1)
    return (rgb[..., ::-1] * 255).round().astype(np.uint8)


def _outline(name: str, cx: float, cy: float, sx: float, sy: float, w: float, z: float, rgba: str) -> list[str]:
    """Four thin strips drawing a rectangle's outline of width w, outer size sx x sy."""
    strips = [(cx + (sx - w) / 2, cy, w / 2, sy / 2), (cx - (sx - w) / 2, cy, w / 2, sy / 2),
              (cx, cy + (sy - w) / 2, sx / 2 - w, w / 2), (cx, cy - (sy - w) / 2, sx / 2 - w, w / 2)]
    return [f'<geom name="{name}_{i}" class="decal" type="box" size="{hx:.6f} {hy:.6f} 0.0001" '
            f'pos="{px:.6f} {py:.6f} {z:.6f}" rgba="{rgba}"/>' for i, (px, py, hx, hy) in enumerate(strips)]


def arena(lighting: Lighting, places: dict[str, tuple[float, float, float]], calibration_tag: bool = False,
          overview_camera: bool = True, table_texture_seed: int | None = None) -> ModelPart:
    """The arena. The calibration tag is always there (it lies flat under everything); ``calibration_tag``
    only says whether it starts visible (:data:`HIDDEN_GROUP` hides it). ``table_texture_seed`` gives the table
    a wood-grain texture drawn from that seed instead of its plain colour."""
    part = ModelPart("arena")
    part.defaults.append('<default class="table"><geom group="0" contype="1" conaffinity="1" '
                         'friction="0.8 0.005 0.0001"/></default>')
    part.assets += [
        '<texture name="sky" type="skybox" builtin="gradient" rgb1="0.78 0.80 0.84" rgb2="0.42 0.44 0.48" '
        'width="64" height="64"/>',
        '<texture name="tex_calib" type="2d" file="calib.png"/>',
        '<material name="mat_calib" texture="tex_calib" specular="0" shininess="0"/>',
    ]
    part.files["calib.png"] = png_bytes(tag_image(CALIBRATION_TAG_ID, CALIBRATION_TAG_SIZE, CALIBRATION_TAG_FACE,
                                                  cell_px=32))
    part.visual.append(f'<headlight ambient="{fmt(lighting._colour(lighting.ambient))}" diffuse="0 0 0" '
                       'specular="0 0 0"/>')
    part.worldbody.append(
        f'<light name="key" pos="{fmt(lighting.key_pos)}" dir="{fmt(lighting.key_dir)}" '
        f'diffuse="{fmt(lighting._colour(lighting.key_diffuse))}" specular="0.05 0.05 0.05" cutoff="75" '
        'exponent="6" castshadow="false"/>')
    if overview_camera:
        part.worldbody.append(f'<camera name="overview" pos="{fmt(OVERVIEW_POS)}" '
                              f'xyaxes="{look_at_xyaxes(OVERVIEW_POS, OVERVIEW_TARGET)}" fovy="{OVERVIEW_FOVY_DEG}"/>')
    if table_texture_seed is not None:
        part.files["table.png"] = png_bytes(table_texture(table_texture_seed))
        part.assets += ['<texture name="tex_table" type="2d" file="table.png"/>',
                        '<material name="mat_table" texture="tex_table" texrepeat="3 3" specular="0.1" '
                        'shininess="0.1"/>']
    cx, cy, _ = WORK_AREA_CENTRE
    ax, ay = WORK_AREA_SIZE
    bw = WORK_AREA_BORDER
    top = TABLE_TOP
    f = CALIBRATION_TAG_FACE / 2
    part.worldbody += [
        # A far wall, so a camera looking forward sees a room rather than black.
        '<geom name="backdrop" class="decal" type="box" size="0.01 1.2 0.8" pos="0.95 0 0.6" rgba="0.78 0.8 0.82 1"/>',
        f'<geom name="table" class="table" type="box" size="0.45 0.45 0.02" pos="0.1 0.05 {top - 0.02:.6g}" '
        + (f'rgba="{fmt(TABLE_RGB)} 1"/>' if table_texture_seed is None else 'material="mat_table"/>'),
        # The sheet: a black rectangle with the white work area on it (visual only, paper-thin).
        f'<geom name="work_border" class="decal" type="box" size="{ax / 2 + bw:.6f} {ay / 2 + bw:.6f} 0.0001" '
        f'pos="{cx} {cy} {top + 0.0001:.6f}" rgba="0.05 0.05 0.05 1"/>',
        f'<geom name="work_area" class="decal" type="box" size="{ax / 2:.6f} {ay / 2:.6f} 0.0001" '
        f'pos="{cx} {cy} {top + 0.0003:.6f}" rgba="0.94 0.94 0.94 1"/>',
        # The calibration tag: its tag frame x axis points to world -x (turned 180 degrees about z).
        f'<geom name="calibration_tag" class="decal" type="box" size="{f:.6f} {f:.6f} 0.0001" '
        f'pos="{cx} {cy} {CALIBRATION_TAG_Z - 0.0001:.6f}" quat="0 0 0 1" material="mat_calib" '
        f'group="{0 if calibration_tag else HIDDEN_GROUP}"/>',
    ]
    for label, (px, py, _) in places.items():  # the place positions, outlined on the sheet
        part.worldbody += _outline(f"zone_{label}", px, py, PLACE_ZONE_SIZE, PLACE_ZONE_SIZE, PLACE_ZONE_LINE,
                                   top + 0.0001, "0.15 0.15 0.15 1")
    return part
