"""The arm, built from a robot profile: base, links and joints, the servo actuators, the wrist camera and the
two-finger gripper.

Frames: every arm joint's MuJoCo angle (qpos, radians) equals the kinematic joint angle of jetarm.md, and the
body ``tool`` is the tool frame of :func:`armsight.robot.kinematics.fk_T_world_tool` (x = approach). The wrist
camera sits at ``profile.T_tool_cam`` (MuJoCo cameras look along -z with y up, OpenCV's along +z with y down:
R_mj = R_cv diag(1, -1, -1)). The sliding-rail variant is a profile with a taller base, nothing more.

Geom classes: ``arm`` the links (group 1), ``gripper`` the palm and upper finger segments (group 2, hidden from
the wrist camera, whose view it would only clip at the bottom edge), ``pad`` the finger pads (the grip's friction).
Every part of the arm collides with the table and the blocks: the arm's classes have contype 2, which nothing's
conaffinity takes but their own affinity 1 (table, blocks, pads) does, so the arm touches the world and the pads
but no arm part touches another by the masks; the pairs the real arm can fold into (the gripper, hand and camera
housing against the upper arm, the forearm and the base) are explicit ``<pair>``s, the same pairs as the core's
:mod:`armsight.robot.collision`, whose part sizes (:data:`~armsight.robot.collision.SHAPES`) the geoms use.
"""

from __future__ import annotations

import math

import numpy as np

from armsight.robot.collision import AGAINST_BASE_PLATE, AGAINST_COLUMN, SELF_PAIRS, SHAPES
from armsight.robot.profile import LIMIT_TOLERANCE_DEG, Links, RobotProfile
from armsight.sim.model.camera import HEIGHT, WIDTH, intrinsics_attrs
from armsight.sim.model.mjcf import ModelPart, fmt, quat_from_R

# Gripper (servo 10): the gap between the finger pads is linear in the pulse, 0 at 700 (fully closed).
# At 540 the commanded gap (19 mm) is narrower than a 3 cm cube, so force-limited fingers squeeze it.
GRIPPER_GAP_OPEN = 0.060  # at pulse 200
GRIPPER_CLOSED_PULSE = 700
GRIPPER_OPEN_PULSE = 200
FINGER_FORCE_N = 4.0
FINGER_LENGTH = 0.036
FINGER_THICK = 0.006
FINGER_WIDTH = 0.022
ARM_RGB = (0.06, 0.06, 0.065)
SERVO_RGB = (0.12, 0.12, 0.13)


def gripper_gap(pulse: float) -> float:
    """Commanded gap between the finger pads (m) for a servo-10 pulse; 0 at 700, wider below."""
    span = GRIPPER_CLOSED_PULSE - GRIPPER_OPEN_PULSE
    return float(np.clip(GRIPPER_GAP_OPEN * (GRIPPER_CLOSED_PULSE - pulse) / span, 0.0, None))


def gripper_pulse(gap: float) -> float:
    span = GRIPPER_CLOSED_PULSE - GRIPPER_OPEN_PULSE
    return GRIPPER_CLOSED_PULSE - gap * span / GRIPPER_GAP_OPEN


def finger_position(pulse: float) -> float:
    """Each finger's slide (half the pad gap, m) for a gripper pulse, within the fingers' travel."""
    return min(gripper_gap(pulse) / 2, GRIPPER_GAP_OPEN / 2)


def joint_ranges_rad(profile: RobotProfile) -> dict[str, np.ndarray]:
    """Each arm joint's range (rad), widened by the vendor's tolerance."""
    return {j.name: np.radians([j.lower_deg - LIMIT_TOLERANCE_DEG, j.upper_deg + LIMIT_TOLERANCE_DEG])
            for j in profile.joints}


def home_joint_angles_rad(profile: RobotProfile) -> list[float]:
    """The arm joints at the profile's observation pose (rad, kinematic convention)."""
    return [math.radians(float(a)) for a in profile.angles_deg(profile.poses.observation)]


def _defaults() -> list[str]:
    h = GRIPPER_GAP_OPEN / 2
    f = FINGER_FORCE_N
    return [
        '<default class="servo"><joint type="hinge" damping="0.05" armature="0.005"/>'
        '<intvelocity kp="40" dampratio="1"/></default>',
        f'<default class="finger"><joint type="slide" range="0 {h + 0.002:.6f}" damping="0.5" armature="0.001"/>'
        f'<intvelocity kp="1200" dampratio="1" forcerange="-{f} {f}" actrange="0 {h:.6f}"/></default>',
        f'<default class="arm"><geom group="1" contype="2" conaffinity="1" condim="3" friction="0.6 0.005 0.0001" '
        f'density="600" rgba="{fmt(ARM_RGB)} 1"/></default>',
        '<default class="gripper"><geom group="2" contype="2" conaffinity="1" condim="3" friction="0.6 0.005 0.0001" '
        'rgba="0.1 0.1 0.1 1" density="600"/></default>',
        '<default class="pad"><geom group="2" contype="1" conaffinity="1" condim="4" friction="1.2 0.02 0.0005" '
        'density="600" rgba="0.15 0.15 0.15 1" solref="0.004 1" solimp="0.95 0.99 0.001"/></default>',
    ]


def _cameras(profile: RobotProfile, wide_canvas: tuple[int, int] | None, K: np.ndarray | None = None) -> str:
    """The wrist camera, its housing and, for lens distortion, a wide twin (children of the tool body)."""
    T_tc = np.asarray(profile.T_tool_cam, dtype=float)
    pos = fmt(T_tc[:3, 3])
    quat = fmt(quat_from_R(T_tc[:3, :3] @ np.diag([1.0, -1.0, -1.0])))
    xml = f'<camera name="wrist" pos="{pos}" quat="{quat}" {intrinsics_attrs(WIDTH, HEIGHT, K)}/>'
    if wide_canvas is not None:
        # Same pose and focal length as the wrist camera on a larger canvas: lens distortion pulls pixels
        # from beyond the 640x480 pinhole frame.
        wide_K = None
        if K is not None:  # the wide twin keeps the focal lengths, its axis at the canvas centre
            wide_K = np.array([[K[0, 0], 0, wide_canvas[0] / 2], [0, K[1, 1], wide_canvas[1] / 2], [0, 0, 1]])
        xml += f'<camera name="wrist_wide" pos="{pos}" quat="{quat}" {intrinsics_attrs(*wide_canvas, wide_K)}/>'
    return xml + (f'<body name="camera_housing" pos="{pos}" gravcomp="1">'
                  f'<geom name="camera_housing" class="arm" type="box" size="{fmt(SHAPES.housing_half)}" '
                  f'pos="{fmt(SHAPES.housing_offset)}" group="2"/></body>')


def _gripper(L: Links) -> str:
    """The palm and the two fingers (children of the tool body; a finger slides along its own axis)."""
    fl, ft, fw = FINGER_LENGTH / 2, FINGER_THICK / 2, FINGER_WIDTH / 2
    upper_half = (L.tool - FINGER_LENGTH) / 2 - 0.012
    upper_x = -FINGER_LENGTH - (L.tool - FINGER_LENGTH) / 2 + 0.012
    ph = SHAPES.palm_half
    xml = f'<geom name="palm" class="gripper" type="box" size="{fmt(ph)}" pos="{-L.tool + ph[0]:.6f} 0 0"/>'
    for side, s in (("left", 1), ("right", -1)):
        axis = "0 1 0" if s > 0 else "0 -1 0"
        xml += (f'<body name="finger_{side}" gravcomp="1">'
                f'<joint name="finger_{side}" class="finger" axis="{axis}"/>'
                f'<geom name="pad_{side}" class="pad" type="box" size="{fl} {ft} {fw}" pos="{-fl} {s * ft} 0"/>'
                f'<geom name="finger_upper_{side}" class="gripper" type="box" size="{upper_half:.6f} {ft} {fw * 0.8}" '
                f'pos="{upper_x:.6f} {s * (ft + 0.004)} 0"/></body>')
    return xml


# The core's self-collision pairs (robot/collision.py) as geom names, and the base's pairs.
_GEOMS = {"upper arm": ["upper_arm"], "elbow servo": ["elbow_servo"], "forearm": ["forearm"],
          "wrist servo": ["wrist_servo"], "hand": ["hand"], "palm": ["palm"],
          "gripper": ["finger_upper_left", "finger_upper_right", "pad_left", "pad_right"],
          "camera housing": ["camera_housing"]}


def _self_pairs() -> list[tuple[str, str]]:
    # The pads touch every arm geom by the masks already (their class collides with everything); the upper arm
    # and the base plate are joined through the yaw link, where the masks leave them apart, as they should at the
    # shoulder, so the pair is explicit.
    pairs = [(g, base) for names, base in ((AGAINST_BASE_PLATE, "base_plate"), (AGAINST_COLUMN, "yaw_column"))
             for n in names for g in _GEOMS[n] if not g.startswith("pad")]
    pairs += [(g, _GEOMS[b][0]) for a, b in SELF_PAIRS for g in _GEOMS[a] if not g.startswith("pad")]
    return pairs


def arm(profile: RobotProfile, wide_canvas: tuple[int, int] | None = None, K: np.ndarray | None = None) -> ModelPart:
    """The arm of ``profile`` standing at the world origin; its home is the observation pose, gripper open.

    ``wide_canvas`` (width, height) adds the wrist camera's wide twin that lens distortion renders from; ``K``
    gives the wrist camera other intrinsics than the nominal ones (a real camera's).
    """
    L = profile.links
    rng = {name: fmt(r) for name, r in joint_ranges_rad(profile).items()}
    mount = L.tool_length - L.tool  # wrist axis to the gripper mount
    s2 = math.sqrt(0.5)
    servo = f'rgba="{fmt(SERVO_RGB)} 1"'
    sh = SHAPES
    plate = sh.base_plate_height
    column = (L.base_height - plate) / 2
    ss = sh.shoulder_servo_half
    g_plate = f'size="{sh.base_radius} {plate / 2}" pos="0 0 {plate / 2}"'
    g_column = f'size="{sh.column_radius} {column:.6f}" pos="0 0 {plate + column:.6f}"'
    g_upper = f'size="{L.link1 / 2:.6f} {fmt(sh.upper_half)}" pos="{L.link1 / 2:.6f} 0 0"'
    g_fore = f'size="{L.link2 / 2:.6f} {fmt(sh.fore_half)}" pos="{L.link2 / 2:.6f} 0 0"'
    g_hand = f'size="{mount / 2:.6f} {fmt(sh.hand_half)}" pos="{mount / 2:.6f} 0 0"'
    across = f'quat="{s2} {s2} 0 0" {servo}'  # a servo's cylinder along the joint axis
    chain = f"""
    <body name="base" pos="0 0 0">
      <geom name="base_plate" class="arm" type="cylinder" {g_plate} {servo}/>
      <body name="link_yaw" gravcomp="1">
        <joint name="j1" class="servo" axis="0 0 1" range="{rng['j1']}"/>
        <geom name="yaw_column" class="arm" type="cylinder" {g_column}/>
        <geom name="shoulder_servo" class="arm" type="box" size="{fmt(ss)}" pos="0 0 {L.base_height:.6f}" {servo}/>
        <body name="link_upper" pos="0 0 {L.base_height:.9f}" gravcomp="1">
          <joint name="j2" class="servo" axis="0 1 0" range="{rng['j2']}"/>
          <geom name="upper_arm" class="arm" type="box" {g_upper}/>
          <body name="link_fore" pos="{L.link1:.9f} 0 0" gravcomp="1">
            <joint name="j3" class="servo" axis="0 1 0" range="{rng['j3']}"/>
            <geom name="elbow_servo" class="arm" type="cylinder" size="{fmt(sh.elbow_servo)}" {across}/>
            <geom name="forearm" class="arm" type="box" {g_fore}/>
            <body name="link_wrist" pos="{L.link2:.9f} 0 0" quat="{s2} 0 {s2} 0" gravcomp="1">
              <joint name="j4" class="servo" axis="0 1 0" range="{rng['j4']}"/>
              <geom name="wrist_servo" class="arm" type="cylinder" size="{fmt(sh.wrist_servo)}" {across}/>
              <body name="link_hand" gravcomp="1">
                <joint name="j5" class="servo" axis="1 0 0" range="{rng['j5']}"/>
                <geom name="hand" class="arm" type="box" {g_hand}/>
                <body name="tool" pos="{L.tool_length:.9f} 0 0" gravcomp="1">
                  <site name="tool_site" size="0.003" rgba="1 1 0 1" group="4"/>
                  {_cameras(profile, wide_canvas, K)}
                  {_gripper(L)}
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>"""
    part = ModelPart("arm", defaults=_defaults(), worldbody=[chain])
    part.contact.append('<exclude body1="finger_left" body2="finger_right"/>')
    part.contact += [f'<pair geom1="{a}" geom2="{b}"/>' for a, b in _self_pairs()]
    part.actuators += [f'<intvelocity name="a_{j.name}" class="servo" joint="{j.name}" actrange="{rng[j.name]}"/>'
                       for j in profile.joints]
    part.actuators += ['<intvelocity name="a_finger_left" class="finger" joint="finger_left"/>',
                       '<intvelocity name="a_finger_right" class="finger" joint="finger_right"/>']
    # Each actuator integrates its control into a reference (its activation): at home it holds the pose.
    angles = home_joint_angles_rad(profile)
    half = finger_position(profile.gripper.open_pulse)
    part.key_qpos = [*angles, half, half]
    part.key_act = [*angles, half, half]
    if wide_canvas is not None:
        part.offscreen = wide_canvas
    return part
