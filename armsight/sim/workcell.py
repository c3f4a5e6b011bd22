"""The simulated JetArm workcell: MuJoCo physics, bus servos, wrist and overview cameras, ground truth.

The workcell owns simulated time. Nothing moves unless someone advances the clock (``clock.sleep`` or
:meth:`Workcell.advance`), and nothing is rendered unless someone asks for a frame, so a run is a pure
function of its inputs.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

from armsight.sim.gl_backend import check_renderable, ensure_gl_backend

ensure_gl_backend()

import cv2  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from armsight.errors import ConfigError, signals_deferred  # noqa: E402
from armsight.geometry.camera_model import CameraModel  # noqa: E402
from armsight.geometry.work_area import WORK_AREA_CENTRE  # noqa: E402
from armsight.robot.profile import RobotProfile  # noqa: E402
from armsight.sim.depth_buffer import DepthOnly  # noqa: E402
from armsight.sim.frustum import FrustumCull, cullable  # noqa: E402
from armsight.sim.lens import USB_CAMERA_D, distortion_maps  # noqa: E402
from armsight.sim.model.arena import CALIBRATION_TAG_Z, HIDDEN_GROUP  # noqa: E402
from armsight.sim.model.arm import finger_position, gripper_gap, gripper_pulse  # noqa: E402
from armsight.sim.model.camera import HEIGHT, WIDTH, camera_matrix  # noqa: E402
from armsight.sim.model.mjcf import quat_from_R  # noqa: E402
from armsight.sim.model.scene import scenario_model  # noqa: E402
from armsight.sim.readback import ColourReader  # noqa: E402
from armsight.sim.realism import ErrorModel, Errors  # noqa: E402
from armsight.sim.scenario import BlockPlacement, ScenarioConfig, layout_blocks  # noqa: E402
from armsight.vision.frame import Frame  # noqa: E402

NOISE_SIGMA = 2.5  # grey levels, like a real sensor's read noise
FRAME_RATE = 30.0
SHADE_STEP = 4  # pixels between the rays the moving shadow is worked out on
# The vendor clamps a move's duration to this before sending it (jetarm.md).
MIN_DURATION_S, MAX_DURATION_S = 0.02, 30.0
OPENCV_FROM_MUJOCO_CAM = np.diag([1.0, -1.0, -1.0, 1.0])


@dataclass
class BlockTruth:
    name: str
    label: str
    position: np.ndarray  # (3,) centre of the cube, world frame
    yaw_deg: float  # colour cubes in [-45, 45) (they repeat every 90 degrees), tag blocks in [-180, 180)
    size: float  # cube edge (the catalogue's), metres


@dataclass
class GroundTruth:
    blocks: list[BlockTruth]
    T_world_cam: np.ndarray  # (4, 4) wrist camera, OpenCV convention (z forward, y down)
    K: np.ndarray  # (3, 3)
    time: float
    target: BlockTruth | None = None  # the moving target's carrier, when the scenario has one
    gripper_gap: float = 0.0  # metres between the finger pads
    D: np.ndarray | None = None  # the true lens distortion of the wrist frames (K above is the true K too)


def wrist_camera_model(lens_distortion: bool = False) -> CameraModel:
    """The simulated wrist camera: the model's intrinsics and image size, with the USB camera's lens when the
    scenario asks for ``lens_distortion`` (what a workcell's frames carry)."""
    D = USB_CAMERA_D if lens_distortion else np.zeros(5)
    return CameraModel(K=camera_matrix(), D=D.copy(), width=WIDTH, height=HEIGHT)


def _wrap(deg: float, period: float) -> float:
    half = period / 2
    return float((deg + half) % period - half)


# The clock, bus and camera a Workcell hands out refer back to it weakly: the cell is freed (with its model,
# data and renderers) as soon as its owner drops it, not at the garbage collector's next pass.


class SimClock:
    """Simulated time: ``sleep`` steps the physics."""

    def __init__(self, cell: Workcell) -> None:
        self._cell = weakref.proxy(cell)

    def now(self) -> float:
        return self._cell.now()

    def sleep(self, seconds: float) -> None:
        self._cell.advance(seconds)


class SimServoBus:
    """The bus servos of the simulated arm (ids 1..5 and the gripper's 10), moved with linear ramps."""

    def __init__(self, cell: Workcell) -> None:
        self._cell = weakref.proxy(cell)

    def move(self, duration_s: float, targets: Sequence[tuple[int, int]]) -> None:
        self._cell._start_move(duration_s, targets)

    def read_positions(self, servo_ids: Sequence[int]) -> dict[int, int]:
        return self._cell._read_pulses(servo_ids)

    def stop(self) -> None:
        self._cell._stop_servos()


class WristCamera:
    """The wrist camera as a camera source: ``read`` renders the frame at the current simulated time."""

    def __init__(self, cell: Workcell) -> None:
        self._cell = weakref.proxy(cell)
        self._seq = 0
        self.frame_rate = FRAME_RATE
        # The true camera pose when the last frame was taken (ground truth for that frame).
        self.last_T_world_cam: np.ndarray | None = None

    def read(self) -> Frame:
        image = self._cell.render_wrist()
        self._seq += 1
        self.last_T_world_cam = self._cell.T_world_cam()
        return Frame(image=image, info=self._cell.camera_info, stamp=self._cell.now(), seq=self._seq)

    def close(self) -> None:
        pass


class Workcell:
    def __init__(self, scenario: ScenarioConfig | None, profile: RobotProfile, errors: Errors | None = None) -> None:
        """``errors`` overrides the realism level's draw (tests, calibrations scored against known errors)."""
        self.scenario = scenario = scenario if scenario is not None else ScenarioConfig()
        scenario.validate()
        self.profile = profile
        self.placements: list[BlockPlacement] = layout_blocks(scenario)
        self._noise_rng = np.random.default_rng([scenario.seed, 2])
        # The errors of the realism level (none at nominal): the apps get ``profile`` and the nominal
        # camera_info, the model is built with the true arm and camera.
        self.errors = (errors if errors is not None
                       else ErrorModel.draw(scenario.realism, scenario.seed, scenario.arm_seed))
        self._servo_rng = np.random.default_rng([scenario.seed, 3])
        cam = self.errors.camera
        self._K_true = cam.K_true(camera_matrix())
        if cam.distorted:
            self._D_true = cam.D_true(USB_CAMERA_D)
        else:
            self._D_true = USB_CAMERA_D.copy() if scenario.lens_distortion else np.zeros(5)
        distorted = scenario.lens_distortion or cam.distorted
        self._distortion = distortion_maps(self._K_true, self._D_true) if distorted else None
        built = scenario_model(scenario, profile, self.placements,
                               wide_canvas=self._distortion.canvas if self._distortion else None,
                               errors=None if self.errors.nominal else self.errors,
                               K=None if self.errors.nominal else self._K_true)
        self.xml = built.xml
        self.model = mujoco.MjModel.from_xml_string(built.xml, assets=built.assets)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._dt = float(m.opt.timestep)
        self._steps = 0
        self._joint_qadr = np.array([m.jnt_qposadr[m.joint(j.name).id] for j in profile.joints])
        self._finger_qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in ("finger_left", "finger_right")])
        self._servo_ids = (*profile.arm_servo_ids, profile.gripper.servo_id)
        # Ramps in servo space: joint angles (rad) for 1..5, half the pad gap (m) for the gripper. Each
        # actuator integrates its control (a velocity) into its reference, so a linear ramp is a constant
        # control between two step counts, and whole stretches of physics run in one mj_step call.
        n = len(self._servo_ids)
        self._r_goal = np.zeros(n)
        self._r_vel = np.zeros(n)
        self._r_end = np.zeros(n, dtype=np.int64)  # step count at which the ramp is done
        self._r_active = np.zeros(n, dtype=bool)
        self._act_adr = [int(m.actuator_actadr[m.actuator(f"a_{j.name}").id]) for j in profile.joints]
        self._finger_act_adr = [int(m.actuator_actadr[m.actuator(f"a_{f}").id])
                                for f in ("finger_left", "finger_right")]
        m.actuator_actearly[:] = 1  # forces follow this step's reference, not the last one's
        self._wrist_cam_id = m.camera("wrist").id
        self._tool_site = m.site("tool_site").id
        self._block_bodies = [m.body(p.name).id for p in self.placements]
        self._block_names = {p.name for p in self.placements}
        self._carrier_mocap = m.body_mocapid[m.body("carrier").id] if scenario.moving_target else -1
        self._calib_geom = m.geom("calibration_tag").id
        self._board_mocap = m.body_mocapid[m.body("chessboard").id] if scenario.chessboard else -1
        self._renderers: dict[str, mujoco.Renderer] = {}
        self._readers: dict[str, ColourReader] = {}
        self._depth_buffers: list[DepthOnly] = []
        self._cameras: dict[str, mujoco.MjvCamera] = {}
        self._culls: dict[str, FrustumCull | None] = {}
        self._wrist_opt = mujoco.MjvOption()
        self._wrist_opt.geomgroup[2] = 0  # the gripper would only clip the bottom edge of the wrist view
        self._overview_opt = mujoco.MjvOption()
        self._last_render: tuple[int, np.ndarray] | None = None
        self.camera_info = wrist_camera_model(scenario.lens_distortion)
        self.clock = SimClock(self)
        self.bus = SimServoBus(self)
        self.wrist_camera = WristCamera(self)
        self.set_pose(profile.poses.observation, gripper=profile.gripper.open_pulse)

    # ---- time ------------------------------------------------------------------------------------------
    def now(self) -> float:
        return self._steps * self._dt

    def advance(self, seconds: float) -> None:
        """Step the physics ``seconds`` of simulated time (rounded to whole steps)."""
        if seconds < 0:
            raise ConfigError("cannot advance by a negative time", key="seconds", value=seconds)
        stop_at = self._steps + int(round(seconds / self._dt))
        m, d = self.model, self.data
        while self._steps < stop_at:
            active = self._r_active
            next_event = int(self._r_end[active].min()) if active.any() else stop_at
            k = min(stop_at, next_event) - self._steps
            if k > 0:
                self._set_velocities()
                mujoco.mj_step(m, d, nstep=k)
                self._steps += k
            done = active & (self._r_end <= self._steps)
            if done.any():
                self._r_active &= ~done
                self._set_references(np.where(done, self._r_goal, self._references()))
        self._set_velocities()

    def _references(self) -> np.ndarray:
        act = self.data.act
        return np.array([*(act[a] for a in self._act_adr), act[self._finger_act_adr[0]]])

    def _set_references(self, values: np.ndarray) -> None:
        act = self.data.act
        for a, v in zip(self._act_adr, values[:5], strict=True):
            act[a] = v
        for a in self._finger_act_adr:
            act[a] = values[5]

    def _set_velocities(self) -> None:
        v = np.where(self._r_active, self._r_vel, 0.0)
        ctrl = self.data.ctrl
        ctrl[:5] = v[:5]
        ctrl[5] = ctrl[6] = v[5]

    # ---- servos ----------------------------------------------------------------------------------------
    def _servo_value(self, servo_id: int, pulse: float) -> float:
        """Where a servo commanded to ``pulse`` puts its joint: a mis-zeroed servo turns to the angle of
        ``pulse + offset`` (the realism level's zero offset)."""
        g = self.profile.gripper
        if servo_id == g.servo_id:
            return gripper_gap(pulse) / 2
        pulse = pulse + self.errors.robot.servo_offsets.get(int(servo_id), 0)
        return math.radians(float(self.profile.joint(servo_id).angle_deg(pulse)))

    def _clip_pulse(self, servo_id: int, pulse: float) -> float:
        """A servo holds its pulse range (the real ones clamp there too)."""
        g = self.profile.gripper
        spec = g if servo_id == g.servo_id else self.profile.joint(servo_id)
        return float(np.clip(pulse, spec.pulse_min, spec.pulse_max))

    def _current_values(self) -> np.ndarray:
        q = self.data.qpos
        return np.concatenate([q[self._joint_qadr], [q[self._finger_qadr].mean()]])

    def _index(self, servo_id: int) -> int:
        try:
            return self._servo_ids.index(int(servo_id))
        except ValueError:
            raise ConfigError(f"no such servo on the simulated arm; ids are {list(self._servo_ids)}",
                              key="servo_id", value=servo_id) from None

    def _start_move(self, duration_s: float, targets: Sequence[tuple[int, int]]) -> None:
        duration = float(np.clip(duration_s, MIN_DURATION_S, MAX_DURATION_S))
        cur = self._current_values()
        refs = self._references()
        max_speed = self.profile.max_speed_deg_per_s
        for servo_id, pulse in targets:
            i = self._index(servo_id)
            pulse = self._clip_pulse(servo_id, pulse)
            band = self.errors.robot.deadband_pulses
            if band > 0 and i != 5:
                # A servo stops anywhere inside its deadband around the target.
                pulse = pulse + float(self._servo_rng.uniform(-band, band))
            goal = self._servo_value(servo_id, pulse)
            if i == 5:
                # The gripper servo turns as far as its pulses say, whatever the fingers then do.
                turn_deg = abs(pulse - gripper_pulse(2 * cur[i])) * self.profile.gripper.deg_per_pulse
            else:
                turn_deg = abs(math.degrees(goal - cur[i]))
            steps = max(1, int(round(max(duration, turn_deg / max_speed) / self._dt)))
            # The ramp starts from where the servo is, not from where it was told to be.
            refs[i] = cur[i]
            self._r_goal[i] = goal
            self._r_vel[i] = (goal - cur[i]) / (steps * self._dt)
            self._r_end[i] = self._steps + steps
            self._r_active[i] = True
        self._set_references(refs)
        self._set_velocities()

    def _stop_servos(self) -> None:
        self._r_active[:] = False
        self._set_references(self._current_values())
        self._set_velocities()

    def _read_pulses(self, servo_ids: Sequence[int]) -> dict[int, int]:
        cur = self._current_values()
        out = {}
        for sid in servo_ids:
            i = self._index(sid)
            if i == 5:
                p = gripper_pulse(2 * cur[i])
            else:
                # The servo reads its own position less its zero offset (it "reads" where it thinks it is),
                # with read-back noise.
                p = float(self.profile.joint(sid).pulse(math.degrees(cur[i])))
                p -= self.errors.robot.servo_offsets.get(int(sid), 0)
                if self.errors.robot.read_noise_pulses > 0:
                    p += float(self._servo_rng.normal(0.0, self.errors.robot.read_noise_pulses))
            out[int(sid)] = int(round(self._clip_pulse(sid, p)))
        return out

    def joint_angles_deg(self) -> np.ndarray:
        """The simulated joints' angles now (kinematic convention, degrees)."""
        return np.degrees(self.data.qpos[self._joint_qadr])

    def set_pose(self, pulses: Sequence[float], gripper: float | None = None, settle_s: float = 0.1) -> None:
        """Teleport the arm to these pulses (servos 1..5) and the gripper (default open), hold there, let things
        settle."""
        if gripper is None:
            gripper = self.profile.gripper.open_pulse
        if len(pulses) != len(self.profile.joints):
            raise ConfigError("set_pose needs 5 arm pulses", key="pulses", value=list(pulses))
        vals = [self._servo_value(sid, self._clip_pulse(sid, p))
                for sid, p in zip(self.profile.arm_servo_ids, pulses, strict=True)]
        half_gap = self._servo_value(self.profile.gripper.servo_id, float(gripper))
        d = self.data
        d.qpos[self._joint_qadr] = vals
        d.qpos[self._finger_qadr] = finger_position(float(gripper))
        d.qvel[:] = 0.0
        self._r_active[:] = False
        self._r_goal[:] = [*vals, half_gap]
        self._set_references(self._r_goal.copy())
        self._set_velocities()
        mujoco.mj_forward(self.model, d)
        if settle_s > 0:
            self.advance(settle_s)

    # ---- cameras ---------------------------------------------------------------------------------------
    @property
    def K(self) -> np.ndarray:
        """The wrist camera's true intrinsics (the nominal ones unless the realism level draws others)."""
        return self._K_true.copy()

    def _sync(self) -> None:
        # mj_step leaves positions one step ahead of the derived frames; bring those up to date.
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)

    def T_world_cam(self) -> np.ndarray:
        """The wrist camera's true pose now (OpenCV convention: z forward, y down)."""
        self._sync()
        T = np.eye(4)
        T[:3, :3] = self.data.cam_xmat[self._wrist_cam_id].reshape(3, 3)
        T[:3, 3] = self.data.cam_xpos[self._wrist_cam_id]
        return T @ OPENCV_FROM_MUJOCO_CAM

    def T_world_tool(self) -> np.ndarray:
        self._sync()
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[self._tool_site].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[self._tool_site]
        return T

    def _renderer(self, name: str, width: int, height: int, skybox: bool = False) -> mujoco.Renderer:
        r = self._renderers.get(name)
        if r is None:
            check_renderable()
            # The context's offscreen buffer is the model's offwidth x offheight (room for the largest render);
            # every frame clears all of it, so each renderer gets a buffer of exactly its own size (the same
            # pixels: the viewport is that size either way; a quarter of a wrist frame's time less).
            vis = self.model.vis.global_
            room = (vis.offwidth, vis.offheight)
            vis.offwidth, vis.offheight = width, height
            try:
                r = mujoco.Renderer(self.model, height=height, width=width)
            finally:
                vis.offwidth, vis.offheight = room
            # The wrist camera never sees the sky, and drawing it costs a third of a frame.
            r.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = int(skybox)
            # No stencil beside the depth (nothing here reflects): a third of a frame's rasterising less.
            with signals_deferred():
                self._depth_buffers.append(DepthOnly(r, self.model))
            _unsplittable(r)
            self._renderers[name] = r
            self._readers[name] = ColourReader(r)
        return r

    def _render_colour(self, name: str, width: int, height: int, camera: str, scene_option: mujoco.MjvOption,
                       skybox: bool = False) -> np.ndarray:
        """Camera ``camera``'s view now through renderer ``name``, BGR uint8 (a new array)."""
        r = self._renderer(name, width, height, skybox=skybox)
        cam = self._cameras.get(camera)
        if cam is None:
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            cam.fixedcamid = self.model.camera(camera).id
            self._cameras[camera] = cam
        with signals_deferred():
            self._update_scene(name, r, cam, scene_option)
            return self._readers[name].render()

    def _update_scene(self, name: str, r: mujoco.Renderer, cam: mujoco.MjvCamera, option: mujoco.MjvOption) -> None:
        """What Renderer.update_scene does, without building the camera and checking its id every frame, and
        without the geoms the camera cannot see (sim/frustum.py: the same pixels), moved to the hidden group
        while the scene is made."""
        m = self.model
        cull = self._culls.get(name)
        hide = cull.outside(self.data) if cull and not option.geomgroup[HIDDEN_GROUP] else None
        if hide is not None:
            groups = m.geom_group
            kept = groups[hide]
            groups[hide] = HIDDEN_GROUP
        try:
            mujoco.mjv_updateScene(m, self.data, option, None, cam, int(mujoco.mjtCatBit.mjCAT_ALL), r.scene)
        finally:
            if hide is not None:
                groups[hide] = kept
        if name not in self._culls:
            self._culls[name] = (FrustumCull(m, cam.fixedcamid, r.scene.camera[0], r.width / r.height)
                                 if cullable(m) else None)

    def render_pinhole_wrist(self) -> np.ndarray:
        """The wrist view as a perfect pinhole camera (BGR uint8), before noise and distortion."""
        if self._last_render is not None and self._last_render[0] == self._steps:
            return self._last_render[1]
        self._sync()
        bgr = self._render_colour("wrist", WIDTH, HEIGHT, "wrist", self._wrist_opt)
        self._last_render = (self._steps, bgr)
        return bgr

    def render_wrist(self) -> np.ndarray:
        """What the wrist camera sees now: BGR uint8 480x640x3, with the scenario's noise and distortion."""
        img = self._distort() if self._distortion is not None else self.render_pinhole_wrist()
        if self.errors.look.shadow is not None:
            img = self._shade(img)
        if self.scenario.sensor_noise:
            noise = self._noise_rng.normal(0.0, NOISE_SIGMA, size=img.shape)
            img = np.clip(img.astype(np.float32) + noise.astype(np.float32), 0, 255).astype(np.uint8)
        return img

    def _distort(self) -> np.ndarray:
        dist = self._distortion
        self._sync()
        wide = self._render_colour("wrist_wide", *dist.canvas, "wrist_wide", self._wrist_opt)
        return cv2.remap(wide, dist.map_x, dist.map_y, interpolation=cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)

    def _shade(self, img: np.ndarray) -> np.ndarray:
        """The moving shadow: each pixel darkened by the shadow's factor where its ray meets the table plane
        (a block's top is darkened as the table point behind it: a few mm of parallax at the block's height).
        The factor is worked out every SHADE_STEP pixels and interpolated: the band's edge is soft over a
        centimetre or more (tens of pixels), and a frame's shading then costs a sixteenth of the rays."""
        h, w = img.shape[:2]
        if getattr(self, "_rays", None) is None:
            u, v = np.meshgrid(np.arange(0, w + SHADE_STEP, SHADE_STEP, dtype=np.float64),
                               np.arange(0, h + SHADE_STEP, SHADE_STEP, dtype=np.float64))
            self._ray_grid = u.shape
            pts = np.stack([u.ravel(), v.ravel()], axis=-1).reshape(-1, 1, 2)
            n = cv2.undistortPoints(pts, self._K_true, self._D_true).reshape(-1, 2)
            self._rays = np.hstack([n, np.ones((n.shape[0], 1))])
        T = self.T_world_cam()
        d = self._rays @ T[:3, :3].T
        c = T[:3, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(d[:, 2] < -1e-9, -c[2] / d[:, 2], np.nan)
        x, y = c[0] + t * d[:, 0], c[1] + t * d[:, 1]
        f = np.where(np.isfinite(t), self.errors.look.shadow.factor(x, y, self.now()), 1.0)
        gh, gw = self._ray_grid
        # Grid point (i, j) is pixel (j * STEP, i * STEP): pixel (u, v) reads the grid at (u / STEP, v / STEP).
        to_grid = np.array([[1.0 / SHADE_STEP, 0.0, 0.0], [0.0, 1.0 / SHADE_STEP, 0.0]])
        f = cv2.warpAffine(f.reshape(gh, gw).astype(np.float32), to_grid, (w, h),
                           flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE)
        return np.clip(img.astype(np.float32) * f[..., None], 0, 255).round().astype(np.uint8)

    def render_segmentation(self, geoms: bool = False) -> np.ndarray:
        """Per wrist-camera pixel, the name of the block (or ``carrier``) drawn there, else "" (with ``geoms``:
        the name of the geom drawn there, e.g. ``table``, ``work_area``, a block's, a distractor's): of the
        pinhole view, or at a realistic level of the distorted frame :meth:`render_wrist` gives."""
        self._sync()
        m = self.model
        wide = self.errors.camera.distorted
        r = self._renderer("wrist_wide", *self._distortion.canvas) if wide else self._renderer("wrist", WIDTH, HEIGHT)
        r.enable_segmentation_rendering()
        try:
            r.update_scene(self.data, camera="wrist_wide" if wide else self._wrist_cam_id,
                           scene_option=self._wrist_opt)
            seg = r.render()
        finally:
            r.disable_segmentation_rendering()
        names = np.array([""] * m.ngeom + [""], dtype=object)
        for g in range(m.ngeom):
            body = m.body(m.geom_bodyid[g]).name
            if geoms:
                names[g] = m.geom(g).name
            elif body in self._block_names or body == "carrier":
                names[g] = body
        ids = np.where(seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM, seg[..., 0], m.ngeom)
        if wide:
            dist = self._distortion
            ids = cv2.remap(ids.astype(np.float32), dist.map_x, dist.map_y, interpolation=cv2.INTER_NEAREST,
                            borderMode=cv2.BORDER_REPLICATE).astype(np.int64)
        return names[ids]

    def render_overview(self, width: int = 640, height: int = 480) -> np.ndarray:
        """The fixed overview camera (for videos and people), BGR uint8."""
        if not self.scenario.overview_camera:
            raise ConfigError("this scenario has no overview camera", key="overview_camera", value=False)
        self._sync()
        return self._render_colour(f"overview{width}x{height}", width, height, "overview", self._overview_opt,
                                   skybox=True)

    # ---- ground truth and scripted targets -------------------------------------------------------------
    def _body_truth(self, body_id: int, name: str, label: str) -> BlockTruth:
        d = self.data
        R = d.xmat[body_id].reshape(3, 3)
        yaw = math.degrees(math.atan2(R[1, 0], R[0, 0]))
        cat = self.scenario.cat
        plain_cube = label in cat and not cat[label].is_tag  # a colour cube repeats every quarter turn
        yaw = _wrap(yaw, 90.0) if plain_cube else _wrap(yaw, 360.0)
        return BlockTruth(name=name, label=label, position=d.xpos[body_id].copy(), yaw_deg=yaw,
                          size=cat.block_size)

    def ground_truth(self) -> GroundTruth:
        self._sync()
        blocks = [self._body_truth(b, p.name, p.label)
                  for b, p in zip(self._block_bodies, self.placements, strict=True)]
        target = None
        if self.scenario.moving_target:
            target = self._body_truth(self.model.body("carrier").id, "carrier", self.scenario.moving_target)
        gap = float(self.data.qpos[self._finger_qadr].sum())
        return GroundTruth(blocks=blocks, T_world_cam=self.T_world_cam(), K=self.K, time=self.now(),
                           target=target, gripper_gap=gap, D=self._D_true.copy())

    def set_carrier_pose(self, position: Sequence[float], yaw_deg: float = 0.0) -> None:
        """Move the moving target's carrier (a mocap body) to this position and yaw, now."""
        if self._carrier_mocap < 0:
            raise ConfigError("this scenario has no moving target", key="moving_target", value=None)
        self.data.mocap_pos[self._carrier_mocap] = np.asarray(position, dtype=float)
        h = math.radians(yaw_deg) / 2
        self.data.mocap_quat[self._carrier_mocap] = (math.cos(h), 0.0, 0.0, math.sin(h))
        self._last_render = None

    def set_board_pose(self, T_world_board: np.ndarray) -> None:
        """Pose the chessboard plate (a mocap body) now. Board frame: OpenCV's, origin at the first inner
        corner, x along a row of corners, y down the columns, z into the plate (away from its printed face)."""
        if self._board_mocap < 0:
            raise ConfigError("this scenario has no chessboard", key="chessboard", value=False)
        T = np.asarray(T_world_board, dtype=float)
        R = T[:3, :3] if T.shape == (4, 4) else np.zeros((3, 3))
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise ConfigError("T_world_board must be a 4x4 rigid transform", key="T_world_board", value=T.tolist())
        self.data.mocap_pos[self._board_mocap] = T[:3, 3]
        self.data.mocap_quat[self._board_mocap] = quat_from_R(R)
        self._last_render = None

    def T_world_board(self) -> np.ndarray:
        """The chessboard's frame in the world now (see :meth:`set_board_pose`)."""
        if self._board_mocap < 0:
            raise ConfigError("this scenario has no chessboard", key="chessboard", value=False)
        self._sync()
        b = self.model.body("chessboard").id
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[b].reshape(3, 3)
        T[:3, 3] = self.data.xpos[b]
        return T

    def place_block(self, name: str, position: Sequence[float], yaw_deg: float = 0.0) -> None:
        """Teleport a block (by its name, e.g. ``block0_red``) to rest at this centre and yaw."""
        names = [p.name for p in self.placements]
        if name not in names:
            raise ConfigError(f"no such block; blocks are {names}", key="name", value=name)
        m = self.model
        j = m.joint(f"{name}_free").id
        adr, vadr = m.jnt_qposadr[j], m.jnt_dofadr[j]
        h = math.radians(yaw_deg) / 2
        self.data.qpos[adr:adr + 7] = [*map(float, position), math.cos(h), 0.0, 0.0, math.sin(h)]
        self.data.qvel[vadr:vadr + 6] = 0.0
        mujoco.mj_forward(m, self.data)
        self._last_render = None

    def T_world_calibration_tag(self) -> np.ndarray:
        """The calibration tag's frame (OpenCV/AprilTag convention, z out of the tag) in the world frame:
        at the work-area centre, turned 180 degrees about z (x to world -x, y to world -y)."""
        cx, cy, _ = WORK_AREA_CENTRE
        return np.array([[-1.0, 0.0, 0.0, cx], [0.0, -1.0, 0.0, cy], [0.0, 0.0, 1.0, CALIBRATION_TAG_Z],
                         [0.0, 0.0, 0.0, 1.0]])

    def set_calibration_tag(self, visible: bool) -> None:
        self.model.geom_group[self._calib_geom] = 0 if visible else HIDDEN_GROUP
        self._last_render = None

    def close(self) -> None:
        for b in self._depth_buffers:
            b.close()
        self._depth_buffers.clear()
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
        self._readers.clear()

    def __enter__(self) -> Workcell:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["BlockTruth", "GroundTruth", "SimClock", "SimServoBus", "WristCamera", "Workcell"]


def _unsplittable(renderer: mujoco.Renderer) -> None:
    """Ctrl-C or SIGTERM raised inside a GL call surfaces as a ctypes.ArgumentError traceback (the exception
    lands in the argument conversion of an EGL call): the CLI's signal exception waits until the call is over."""
    for name in ("update_scene", "render", "close"):
        method = getattr(renderer, name)

        def deferred(*args, _method=method, **kwargs):  # type: ignore[no-untyped-def]
            with signals_deferred():
                return _method(*args, **kwargs)

        setattr(renderer, name, deferred)

