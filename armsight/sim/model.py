"""The workcell's MJCF, generated from the robot profile and a scenario (never a hand-edited copy).

Frames: every arm joint's MuJoCo angle (qpos, radians) equals the kinematic joint angle of jetarm.md, and
the body ``tool`` is the tool frame of :func:`armsight.robot.kinematics.fk_T_world_tool` (x = approach).
The wrist camera sits at ``profile.T_tool_cam`` (MuJoCo cameras look along -z with y up, OpenCV's along +z
with y down: R_mj = R_cv diag(1, -1, -1)).

Geom groups: 0 the table and what lies on it, 1 the arm's links, 2 the gripper (hidden from the wrist
camera, whose view it would only clip at the bottom edge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from armsight.geometry.work_area import PLACE_POSITIONS, WORK_AREA_BORDER, WORK_AREA_CENTRE, WORK_AREA_SIZE
from armsight.robot.profile import JETARM, LIMIT_TOLERANCE_DEG, RobotProfile
from armsight.sim import CALIBRATION_TAG_ID, CALIBRATION_TAG_SIZE
from armsight.sim.scenario import (
    BLOCK_SIZE,
    COLOR_LABELS,
    BlockPlacement,
    tag_id,
)
from armsight.sim.textures import chessboard_image, face_image, png_bytes, tag_image

TIMESTEP = 0.002
WIDTH, HEIGHT = 640, 480
FX = FY = 450.0
CX, CY = 320.0, 240.0
FOVY_DEG = math.degrees(2.0 * math.atan((HEIGHT / 2) / FY))

# Gripper (servo 10): the gap between the finger pads is linear in the pulse, 0 at 700 (fully closed).
# At 540 the commanded gap (19 mm) is narrower than a 3 cm cube, so force-limited fingers squeeze it.
GRIPPER_GAP_OPEN = 0.060  # at pulse 200
GRIPPER_CLOSED_PULSE = 700
GRIPPER_OPEN_PULSE = 200
FINGER_FORCE_N = 4.0
FINGER_LENGTH = 0.036
FINGER_THICK = 0.006
FINGER_WIDTH = 0.022

TAG_BLOCK_TAG_SIZE = 0.025
HIDDEN_GROUP = 5  # no camera renders this geom group
CALIBRATION_TAG_Z = 0.0006  # height of the calibration tag's printed face above the table
PLACE_ZONES = {label: (x, y) for label, (x, y, _) in PLACE_POSITIONS.items()}  # outlined on the sheet
# Colours as MuJoCo rgb; lit top faces render (8-bit OpenCV LAB) near the middle of the vendor thresholds.
BLOCK_RGB = {
    "red": (0.616, 0.204, 0.090),
    "green": (0.169, 0.576, 0.259),
    "blue": (0.208, 0.306, 0.624),
}
TAG_BLOCK_RGB = (0.93, 0.93, 0.93)
TABLE_RGB = (0.435, 0.337, 0.216)
ARM_RGB = (0.06, 0.06, 0.065)
SERVO_RGB = (0.12, 0.12, 0.13)
CARRIER_HOME = (WORK_AREA_CENTRE[0], WORK_AREA_CENTRE[1], BLOCK_SIZE / 2)  # a cube resting at the centre
FACE_HOME = (0.33, 0.0, 0.22)
# The chessboard plate: its frame is OpenCV's board frame (origin at the first inner corner, x along a row of
# corners, y down the columns, z into the plate, away from its printed face). At home it stands upright in
# front of the arm, face toward world -x, out of the observation pose's view.
CHESSBOARD_MARGIN_SQUARES = 1.0
CHESSBOARD_THICKNESS = 0.002
CHESSBOARD_HOME = (0.5, 0.1, 0.35)
CHESSBOARD_HOME_R = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
CHESSBOARD_MAX_TEXELS = 4096  # texture edge

# Light: one spot key light from the front right plus ambient, so a lit table falls off gently (about
# 10 %) across the work area instead of being uniformly bright.
KEY_LIGHT_POS = (0.32, -0.30, 0.40)
KEY_LIGHT_TARGET = (0.16, 0.01, 0.0)
KEY_DIFFUSE = 0.72
AMBIENT = 0.44  # the headlight's, which lights everything alike (a spot's ambient stops at its cone)
# The overview camera: in front of the arm and to its right, seeing the arm, the work area and the zones.
OVERVIEW_POS = (0.50, -0.40, 0.42)
OVERVIEW_TARGET = (0.10, 0.06, 0.06)


@dataclass
class BuiltModel:
    xml: str
    assets: dict[str, bytes] = field(default_factory=dict)


def _f(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _quat_from_R(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix, Shepperd's method (mujoco-free on purpose)."""
    m = np.asarray(R, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [s / 4, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4]
    q = np.array(q)
    return q / np.linalg.norm(q)


def _yaw_quat(yaw_deg: float) -> tuple[float, float, float, float]:
    h = math.radians(yaw_deg) / 2
    return (math.cos(h), 0.0, 0.0, math.sin(h))


def _look_at_xyaxes(pos, target) -> str:
    f = np.asarray(target, float) - np.asarray(pos, float)
    f /= np.linalg.norm(f)
    x = np.cross(f, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(x, f)
    return _f(np.concatenate([x, y]))


def _intrinsics(width: int, height: int) -> str:
    """Camera intrinsics for a width x height render whose optical axis is at OpenCV pixel (w/2, h/2).

    MuJoCo puts the axis on the sensor's centre, which in OpenCV's pixel-centre coordinates is
    (w/2 - 0.5, h/2 - 0.5); the half-pixel principal offset moves it to the K of the issue exactly.
    """
    pixel = 3e-6  # any sensor pitch will do; only the ratios matter
    return (f'resolution="{width} {height}" sensorsize="{width * pixel:.9g} {height * pixel:.9g}" '
            f'focalpixel="{FX:.9g} {FY:.9g}" principalpixel="{PRINCIPAL_OFFSET_PX[0]} {PRINCIPAL_OFFSET_PX[1]}"')


PRINCIPAL_OFFSET_PX = (-0.5, -0.5)


def _arm_xml(profile: RobotProfile, wide_canvas: tuple[int, int] | None = None) -> str:
    L = profile.links
    lim = {j.name: np.radians([j.lower_deg - LIMIT_TOLERANCE_DEG, j.upper_deg + LIMIT_TOLERANCE_DEG])
           for j in profile.joints}
    T_tc = np.asarray(profile.T_tool_cam, dtype=float)
    R_mj = T_tc[:3, :3] @ np.diag([1.0, -1.0, -1.0])
    cam_quat = _quat_from_R(R_mj)
    mount = L.tool_length - L.tool  # wrist axis to the gripper mount
    s2 = math.sqrt(0.5)
    g = GRIPPER_GAP_OPEN / 2
    wide_cam = ""
    if wide_canvas is not None:
        # Same pose and focal length as the wrist camera on a larger canvas: lens distortion pulls pixels
        # from beyond the 640x480 pinhole frame.
        wide_cam = (f'<camera name="wrist_wide" pos="{_f(T_tc[:3, 3])}" quat="{_f(cam_quat)}" '
                    f'{_intrinsics(*wide_canvas)}/>')
    fl, ft, fw = FINGER_LENGTH / 2, FINGER_THICK / 2, FINGER_WIDTH / 2

    def rng(name: str) -> str:
        return _f(lim[name])

    return f"""
    <body name="base" pos="0 0 0">
      <geom class="arm" type="cylinder" size="0.055 0.012" pos="0 0 0.012" rgba="{_f(SERVO_RGB)} 1"/>
      <body name="link_yaw" gravcomp="1">
        <joint name="j1" class="servo" axis="0 0 1" range="{rng('j1')}"/>
        <geom class="arm" type="cylinder" size="0.04 {(L.base_height - 0.024) / 2:.6f}"
              pos="0 0 {0.024 + (L.base_height - 0.024) / 2:.6f}"/>
        <geom class="arm" type="box" size="0.022 0.03 0.02" pos="0 0 {L.base_height:.6f}" rgba="{_f(SERVO_RGB)} 1"/>
        <body name="link_upper" pos="0 0 {L.base_height:.9f}" gravcomp="1">
          <joint name="j2" class="servo" axis="0 1 0" range="{rng('j2')}"/>
          <geom class="arm" type="box" size="{L.link1 / 2:.6f} 0.012 0.018" pos="{L.link1 / 2:.6f} 0 0"/>
          <body name="link_fore" pos="{L.link1:.9f} 0 0" gravcomp="1">
            <joint name="j3" class="servo" axis="0 1 0" range="{rng('j3')}"/>
            <geom class="arm" type="cylinder" size="0.02 0.026" quat="{s2} {s2} 0 0" rgba="{_f(SERVO_RGB)} 1"/>
            <geom class="arm" type="box" size="{L.link2 / 2:.6f} 0.011 0.015" pos="{L.link2 / 2:.6f} 0 0"/>
            <body name="link_wrist" pos="{L.link2:.9f} 0 0" quat="{s2} 0 {s2} 0" gravcomp="1">
              <joint name="j4" class="servo" axis="0 1 0" range="{rng('j4')}"/>
              <geom class="arm" type="cylinder" size="0.018 0.024" quat="{s2} {s2} 0 0" rgba="{_f(SERVO_RGB)} 1"/>
              <body name="link_hand" gravcomp="1">
                <joint name="j5" class="servo" axis="1 0 0" range="{rng('j5')}"/>
                <geom class="arm" type="box" size="{mount / 2:.6f} 0.016 0.016" pos="{mount / 2:.6f} 0 0"/>
                <body name="tool" pos="{L.tool_length:.9f} 0 0" gravcomp="1">
                  <site name="tool_site" size="0.003" rgba="1 1 0 1" group="4"/>
                  <camera name="wrist" pos="{_f(T_tc[:3, 3])}" quat="{_f(cam_quat)}" {_intrinsics(WIDTH, HEIGHT)}/>
                  {wide_cam}
                  <body name="camera_housing" pos="{_f(T_tc[:3, 3])}" gravcomp="1">
                    <geom class="arm" type="box" size="0.012 0.03 0.01" pos="-0.014 0 0.004" group="2"/>
                  </body>
                  <geom class="gripper" type="box" size="0.012 0.036 0.012" pos="{-L.tool + 0.012:.6f} 0 0"/>
                  <body name="finger_left" gravcomp="1">
                    <joint name="finger_left" class="finger" axis="0 1 0"/>
                    <geom name="pad_left" class="pad" type="box" size="{fl} {ft} {fw}" pos="{-fl} {ft} 0"/>
                    <geom class="gripper" type="box" size="{(L.tool - FINGER_LENGTH) / 2 - 0.012:.6f} {ft} {fw * 0.8}"
                          pos="{-FINGER_LENGTH - (L.tool - FINGER_LENGTH) / 2 + 0.012:.6f} {ft + 0.004} 0"/>
                  </body>
                  <body name="finger_right" gravcomp="1">
                    <joint name="finger_right" class="finger" axis="0 -1 0"/>
                    <geom name="pad_right" class="pad" type="box" size="{fl} {ft} {fw}" pos="{-fl} {-ft} 0"/>
                    <geom class="gripper" type="box" size="{(L.tool - FINGER_LENGTH) / 2 - 0.012:.6f} {ft} {fw * 0.8}"
                          pos="{-FINGER_LENGTH - (L.tool - FINGER_LENGTH) / 2 + 0.012:.6f} {-ft - 0.004} 0"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- the gap opens to {2 * g} m -->"""


def _outline(name: str, cx: float, cy: float, sx: float, sy: float, w: float, z: float, rgba: str,
             cls: str = "decal") -> str:
    """Four thin strips drawing a rectangle's outline of width w, outer size sx x sy."""
    parts = []
    for i, (px, py, hx, hy) in enumerate([
        (cx + (sx - w) / 2, cy, w / 2, sy / 2), (cx - (sx - w) / 2, cy, w / 2, sy / 2),
        (cx, cy + (sy - w) / 2, sx / 2 - w, w / 2), (cx, cy - (sy - w) / 2, sx / 2 - w, w / 2),
    ]):
        parts.append(f'<geom name="{name}_{i}" class="{cls}" type="box" size="{hx:.6f} {hy:.6f} 0.0001" '
                     f'pos="{px:.6f} {py:.6f} {z:.6f}" rgba="{rgba}"/>')
    return "\n    ".join(parts)


def _chessboard_xml(pattern: tuple[int, int], square: float, assets: dict[str, bytes], textures: list[str]) -> str:
    """A mocap body ``chessboard`` (frame: the board frame, see CHESSBOARD_HOME) holding the printed plate."""
    cols, rows = pattern
    m = CHESSBOARD_MARGIN_SQUARES
    across = max(cols + 1 + 2 * m, rows + 1 + 2 * m)
    texels = 128
    while texels > 8 and texels * across > CHESSBOARD_MAX_TEXELS:
        texels //= 2
    assets["chessboard.png"] = png_bytes(chessboard_image(cols, rows, m, texels))
    textures.append('<texture name="tex_chessboard" type="2d" file="chessboard.png"/>')
    # Emission keeps a plate that faces away from the key light readable, as a lit sheet of paper would be.
    textures.append('<material name="mat_chessboard" texture="tex_chessboard" specular="0" shininess="0" '
                    'emission="0.45"/>')
    hx, hy = (cols + 1 + 2 * m) * square / 2, (rows + 1 + 2 * m) * square / 2
    centre = ((cols - 1) * square / 2, (rows - 1) * square / 2, CHESSBOARD_THICKNESS / 2)
    # The box's +z face carries the texture upright (image columns along local +x, rows along local -y):
    # turned half a turn about x, local +z faces the camera (board -z) and image rows run along board +y.
    quat = _quat_from_R(CHESSBOARD_HOME_R)
    return (f'<body name="chessboard" mocap="true" pos="{_f(CHESSBOARD_HOME)}" quat="{_f(quat)}">'
            f'<geom name="chessboard_plate" class="decal" type="box" size="{hx:.9g} {hy:.9g} '
            f'{CHESSBOARD_THICKNESS / 2:.9g}" pos="{_f(centre)}" quat="0 1 0 0" material="mat_chessboard"/></body>')


def build_model(profile: RobotProfile = JETARM, placements: list[BlockPlacement] | tuple = (),
                block_rgb: dict[str, tuple[float, float, float]] | None = None,
                calibration_tag: bool = False, moving_target: str | None = None,
                overview_camera: bool = True, wide_canvas: tuple[int, int] | None = None,
                chessboard: tuple[int, int] | None = None, chessboard_square: float = 0.025) -> BuiltModel:
    """MJCF text and its texture assets for the arm, the table and the given blocks.

    ``block_rgb`` overrides colours per block name (shade variation); the calibration tag is always in
    the model and ``calibration_tag`` only sets whether it starts visible. ``chessboard`` (inner corners
    cols, rows) adds the posable chessboard plate with ``chessboard_square`` squares.
    """
    block_rgb = block_rgb or {}
    assets: dict[str, bytes] = {}
    textures = []
    for k in (1, 2, 3):
        assets[f"tag{k}.png"] = png_bytes(tag_image(k, TAG_BLOCK_TAG_SIZE, BLOCK_SIZE))
        textures.append(f'<texture name="tex_tag{k}" type="2d" file="tag{k}.png"/>')
        textures.append(f'<material name="mat_tag{k}" texture="tex_tag{k}" specular="0" shininess="0"/>')
    calib_face = CALIBRATION_TAG_SIZE + 0.02
    assets["calib.png"] = png_bytes(tag_image(CALIBRATION_TAG_ID, CALIBRATION_TAG_SIZE, calib_face, cell_px=32))
    textures.append('<texture name="tex_calib" type="2d" file="calib.png"/>')
    textures.append('<material name="mat_calib" texture="tex_calib" specular="0" shininess="0"/>')
    if moving_target == "face":
        assets["face.png"] = png_bytes(face_image())
        textures.append('<texture name="tex_face" type="2d" file="face.png"/>')
        textures.append('<material name="mat_face" texture="tex_face" specular="0" shininess="0" emission="0.55"/>')

    cx, cy, _ = WORK_AREA_CENTRE
    ax, ay = WORK_AREA_SIZE
    bw = WORK_AREA_BORDER
    top = 0.0  # table top
    world = [
        # A far wall, so a camera looking forward sees a room rather than black.
        '<geom name="backdrop" class="decal" type="box" size="0.01 1.2 0.8" pos="0.95 0 0.6" rgba="0.78 0.8 0.82 1"/>',
        '<geom name="table" type="box" size="0.45 0.45 0.02" pos="0.1 0.05 -0.02" '
        f'rgba="{_f(TABLE_RGB)} 1" friction="0.8 0.005 0.0001" contype="1" conaffinity="1"/>',
        # The sheet: a black rectangle with the white work area on it (visual only, paper-thin).
        f'<geom name="work_border" class="decal" type="box" size="{ax / 2 + bw:.6f} {ay / 2 + bw:.6f} 0.0001" '
        f'pos="{cx} {cy} {top + 0.0001:.6f}" rgba="0.05 0.05 0.05 1"/>',
        f'<geom name="work_area" class="decal" type="box" size="{ax / 2:.6f} {ay / 2:.6f} 0.0001" '
        f'pos="{cx} {cy} {top + 0.0003:.6f}" rgba="0.94 0.94 0.94 1"/>',
        # The calibration tag: its tag frame x axis points to world -x (turned 180 degrees about z).
        f'<geom name="calibration_tag" class="decal" type="box" size="{calib_face / 2:.6f} {calib_face / 2:.6f} '
        f'0.0001" pos="{cx} {cy} {CALIBRATION_TAG_Z - 0.0001:.6f}" quat="0 0 0 1" material="mat_calib" '
        f'group="{0 if calibration_tag else HIDDEN_GROUP}"/>',
    ]
    for label, (px, py) in PLACE_ZONES.items():
        world.append(_outline(f"zone_{label}", px, py, 0.04, 0.04, 0.003, top + 0.0001, "0.15 0.15 0.15 1"))

    blocks = []
    for p in placements:
        q = _yaw_quat(p.yaw_deg)
        if p.label in COLOR_LABELS:
            rgb = block_rgb.get(p.name, BLOCK_RGB[p.label])
            geoms = f'<geom name="{p.name}" class="block" rgba="{_f(rgb)} 1"/>'
        else:
            geoms = (f'<geom name="{p.name}" class="block" rgba="{_f(TAG_BLOCK_RGB)} 1"/>'
                     f'<geom name="{p.name}_tag" class="decal" type="box" '
                     f'size="{BLOCK_SIZE / 2:.6f} {BLOCK_SIZE / 2:.6f} 0.0001" pos="0 0 {BLOCK_SIZE / 2 + 0.0001:.6f}" '
                     f'material="mat_tag{tag_id(p.label)}"/>')
        blocks.append(f'<body name="{p.name}" pos="{_f(p.position)}" quat="{_f(q)}">'
                      f'<freejoint name="{p.name}_free"/>{geoms}</body>')

    carrier = ""
    if moving_target is not None:
        h = BLOCK_SIZE / 2
        if moving_target == "face":
            # A billboard standing upright, its picture facing world -x (toward the arm) at yaw 0.
            carrier = (f'<body name="carrier" mocap="true" pos="{_f(FACE_HOME)}">'
                       '<geom name="carrier_face" class="decal" type="box" size="0.06 0.07 0.002" '
                       'quat="0.5 0.5 -0.5 -0.5" material="mat_face"/></body>')
        elif moving_target in COLOR_LABELS:
            carrier = (f'<body name="carrier" mocap="true" pos="{_f(CARRIER_HOME)}">'
                       f'<geom name="carrier_block" class="decal" type="box" size="{h} {h} {h}" '
                       f'rgba="{_f(BLOCK_RGB[moving_target])} 1"/></body>')
        else:
            carrier = (f'<body name="carrier" mocap="true" pos="{_f(CARRIER_HOME)}">'
                       f'<geom name="carrier_block" class="decal" type="box" size="{h} {h} {h}" '
                       f'rgba="{_f(TAG_BLOCK_RGB)} 1"/>'
                       f'<geom name="carrier_tag" class="decal" type="box" size="{h} {h} 0.0001" '
                       f'pos="0 0 {h + 0.0001:.6f}" material="mat_tag{tag_id(moving_target)}"/></body>')

    board = "" if chessboard is None else _chessboard_xml(chessboard, chessboard_square, assets, textures)

    key_dir = np.asarray(KEY_LIGHT_TARGET) - np.asarray(KEY_LIGHT_POS)
    key_dir /= np.linalg.norm(key_dir)
    cameras = ""
    if overview_camera:
        axes = _look_at_xyaxes(OVERVIEW_POS, OVERVIEW_TARGET)
        cameras = f'<camera name="overview" pos="{_f(OVERVIEW_POS)}" xyaxes="{axes}" fovy="50"/>'

    half_gap = GRIPPER_GAP_OPEN / 2
    servo_actuators = "\n".join(
        f'    <intvelocity name="a_{j.name}" class="servo" joint="{j.name}" actrange="'
        f'{_f(np.radians([j.lower_deg - LIMIT_TOLERANCE_DEG, j.upper_deg + LIMIT_TOLERANCE_DEG]))}"/>'
        for j in profile.joints)
    xml = f"""<mujoco model="jetarm_workcell">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" integrator="implicitfast" cone="elliptic" impratio="20">
    <!-- blocks at rest sleep, so six of them cost nothing until something touches them -->
    <flag sleep="enable"/>
  </option>
  <size memory="8M"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="{max(1024, (wide_canvas or (0, 0))[0])}" offheight="{max(768, (wide_canvas or (0, 0))[1])}"/>
    <headlight ambient="{AMBIENT} {AMBIENT} {AMBIENT}" diffuse="0 0 0" specular="0 0 0"/>
    <map znear="0.01" zfar="20"/>
  </visual>
  <statistic center="0.12 0.05 0.08" extent="0.6"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="{_f(ARM_RGB)} 1"/>
    <default class="servo">
      <joint type="hinge" damping="0.05" armature="0.005"/>
      <intvelocity kp="40" dampratio="1"/>
    </default>
    <default class="finger">
      <joint type="slide" range="0 {half_gap + 0.002:.6f}" damping="0.5" armature="0.001"/>
      <intvelocity kp="1200" dampratio="1" forcerange="-{FINGER_FORCE_N} {FINGER_FORCE_N}" actrange="0 {half_gap:.6f}"/>
    </default>
    <default class="arm"><geom group="1" contype="0" conaffinity="0" density="600"/></default>
    <default class="gripper"><geom group="2" contype="0" conaffinity="0" rgba="0.1 0.1 0.1 1" density="600"/></default>
    <default class="pad">
      <geom group="2" contype="1" conaffinity="1" condim="4" friction="1.2 0.02 0.0005" density="600"
            rgba="0.15 0.15 0.15 1" solref="0.004 1" solimp="0.95 0.99 0.001"/>
    </default>
    <default class="block">
      <geom type="box" size="{BLOCK_SIZE / 2} {BLOCK_SIZE / 2} {BLOCK_SIZE / 2}" contype="1" conaffinity="1"
            condim="4" friction="1.0 0.02 0.0005" density="700" group="0" solref="0.004 1"
            solimp="0.95 0.99 0.001"/>
    </default>
    <!-- rgba at MuJoCo's own default, so that a decal's material colour shows -->
    <default class="decal"><geom group="0" contype="0" conaffinity="0" mass="0.0001" rgba="0.5 0.5 0.5 1"/></default>
  </default>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.78 0.80 0.84" rgb2="0.42 0.44 0.48" width="64"
             height="64"/>
    {chr(10).join('    ' + t for t in textures).strip()}
  </asset>
  <worldbody>
    <light name="key" pos="{_f(KEY_LIGHT_POS)}" dir="{_f(key_dir)}" diffuse="{KEY_DIFFUSE} {KEY_DIFFUSE} {KEY_DIFFUSE}"
           specular="0.05 0.05 0.05" cutoff="75" exponent="6" castshadow="false"/>
    {cameras}
    {chr(10).join('    ' + w for w in world).strip()}
    {_arm_xml(profile, wide_canvas)}
    {chr(10).join('    ' + b for b in blocks).strip()}
    {carrier}
    {board}
  </worldbody>
  <contact>
    <exclude body1="finger_left" body2="finger_right"/>
  </contact>
  <actuator>
{servo_actuators}
    <intvelocity name="a_finger_left" class="finger" joint="finger_left"/>
    <intvelocity name="a_finger_right" class="finger" joint="finger_right"/>
  </actuator>
</mujoco>
"""
    return BuiltModel(xml=xml, assets=assets)


def gripper_gap(pulse: float) -> float:
    """Commanded gap between the finger pads (m) for a servo-10 pulse; 0 at 700, wider below."""
    span = GRIPPER_CLOSED_PULSE - GRIPPER_OPEN_PULSE
    return float(np.clip(GRIPPER_GAP_OPEN * (GRIPPER_CLOSED_PULSE - pulse) / span, 0.0, None))


def gripper_pulse(gap: float) -> float:
    span = GRIPPER_CLOSED_PULSE - GRIPPER_OPEN_PULSE
    return GRIPPER_CLOSED_PULSE - gap * span / GRIPPER_GAP_OPEN
