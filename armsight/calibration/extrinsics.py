"""The calibration tag at the observation pose -> transform.yaml (the vendor's format) and a hand-camera estimate.

The vendor's procedure, which this follows: at the observation pose, detect the calibration tag (tag36h11,
lying at the work-area centre) in several frames, solvePnP on its corners -> T_cam_tag (``extristric``);
``white_area_pose_world`` is the tag's position found through forward kinematics and the hand-camera
transform, T_world_tool T_tool_cam T_cam_tag (written with an identity rotation, as the vendor's files
carry it). Ours on top: knowing where the tag was laid (the work-area centre, turned 180 degrees about z),
the hand-camera transform that explains the observation, T_tool_cam = T_world_tool^-1 T_world_tag
T_cam_tag^-1, written as ``hand2cam_tf_matrix``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armsight.config.transform_file import R_WORLD_TAG_VENDOR, TransformConfig
from armsight.errors import ArmsightError, ConfigError
from armsight.geometry.camera_model import CameraModel
from armsight.geometry.transforms import invert_T, make_T, rpy_from_R
from armsight.geometry.work_area import WORK_AREA_CENTRE
from armsight.robot.kinematics import camera_pose_pulses, forward_kinematics_pulses
from armsight.robot.profile import RobotProfile
from armsight.sim import CALIBRATION_TAG_ID, CALIBRATION_TAG_SIZE  # constants only: mujoco is not imported
from armsight.vision.apriltags import TagDetector, tag_pose

# The simulator's calibration tag; a real sheet may carry another id and size.
DEFAULT_TAG_ID = CALIBRATION_TAG_ID
DEFAULT_TAG_SIZE = CALIBRATION_TAG_SIZE


class TagNotFound(ArmsightError):
    """The calibration tag was not seen (or not in enough frames)."""


def nominal_T_world_tag(height: float = 0.0, centre: tuple[float, float] = WORK_AREA_CENTRE[:2]) -> np.ndarray:
    """Where the calibration tag is laid: the work-area centre, turned 180 degrees about z."""
    return make_T(R_WORLD_TAG_VENDOR, [centre[0], centre[1], height])


def nominal_transform(profile: RobotProfile, tag_height: float = 0.0) -> TransformConfig:
    """The transform.yaml an exact arm and camera mount would produce (the shipped default)."""
    T_world_cam = camera_pose_pulses(profile.poses.observation, profile)
    T_world_tag = nominal_T_world_tag(tag_height)
    T_cam_tag = np.round(invert_T(T_world_cam) @ T_world_tag, 12) + 0.0  # + 0.0: no "-0.0" in the file
    return TransformConfig.from_tag_pose(T_cam_tag, T_world_tag[:3, 3], hand2cam_tf_matrix=profile.T_tool_cam)


@dataclass
class TagObservation:
    corners: np.ndarray  # (4, 2) px, mean over the frames, ArUco order
    frames: int
    spread_px: float  # largest standard deviation of a corner coordinate over the frames


def observe_tag(images: list[np.ndarray], tag_id: int = DEFAULT_TAG_ID, detector: TagDetector | None = None,
                min_frames: int = 3) -> TagObservation:
    """The tag's corners averaged over the frames where it is the only tag with that id."""
    det = detector or TagDetector(ids={tag_id})
    seen = []
    for img in images:
        tags = [t for t in det.detect(img) if t.id == tag_id]
        if len(tags) == 1:
            seen.append(tags[0].corners)
    if len(seen) < min_frames:
        raise TagNotFound(f"calibration tag {tag_id} seen in {len(seen)} of {len(images)} frames; need "
                          f"{min_frames}. Is it on the work-area centre and in view at the observation pose?")
    c = np.array(seen)
    return TagObservation(corners=c.mean(axis=0), frames=len(seen), spread_px=float(c.std(axis=0).max()))


@dataclass
class ExtrinsicsResult:
    transform: TransformConfig
    T_cam_tag: np.ndarray
    reprojection_px: float
    pulses: list[int]
    T_world_tool: np.ndarray
    hand_camera: np.ndarray  # our T_tool_cam estimate
    observation: TagObservation

    def summary(self) -> dict:
        t = self.T_cam_tag[:3, 3]
        roll, pitch, yaw = rpy_from_R(self.T_cam_tag[:3, :3])
        d = self.hand_camera
        return {
            "tag_in_camera_m": [round(float(x), 6) for x in t],
            "tag_in_camera_rpy_deg": [round(float(np.degrees(a)), 4) for a in (roll, pitch, yaw)],
            "white_area_world_m": [round(float(x), 6) for x in self.transform.white_area_pose_world[:3, 3]],
            "reprojection_px": round(self.reprojection_px, 4),
            "frames": self.observation.frames,
            "corner_spread_px": round(self.observation.spread_px, 4),
            "pulses": self.pulses,
            "hand_camera_translation_m": [round(float(x), 6) for x in d[:3, 3]],
        }


def extrinsics_from_observation(obs: TagObservation, camera: CameraModel, pulses: list[int], tag_size: float,
                                profile: RobotProfile, T_tool_cam: np.ndarray | None = None,
                                T_world_tag: np.ndarray | None = None) -> ExtrinsicsResult:
    """solvePnP on the observed corners, then the vendor's file and our hand-camera estimate."""
    T_cam_tag, err = tag_pose(obs.corners, tag_size, camera.K, camera.D)
    T_world_tool = forward_kinematics_pulses(pulses, profile).T_world_tool
    T_tc = profile.T_tool_cam if T_tool_cam is None else np.asarray(T_tool_cam, dtype=float)
    white_area_t = (T_world_tool @ T_tc @ T_cam_tag)[:3, 3]
    T_wt = nominal_T_world_tag() if T_world_tag is None else np.asarray(T_world_tag, dtype=float)
    hand_camera = invert_T(T_world_tool) @ T_wt @ invert_T(T_cam_tag)
    transform = TransformConfig.from_tag_pose(T_cam_tag, white_area_t, hand2cam_tf_matrix=hand_camera)
    return ExtrinsicsResult(transform=transform, T_cam_tag=T_cam_tag, reprojection_px=err, pulses=list(pulses),
                            T_world_tool=T_world_tool, hand_camera=hand_camera, observation=obs)


def extrinsics_from_kinematics(obs: TagObservation, camera: CameraModel, pulses, tag_size: float,
                               profile: RobotProfile, T_tool_cam: np.ndarray, T_world_tag: np.ndarray
                               ) -> ExtrinsicsResult:
    """The camera at the observation pose from the arm's kinematics, T_world_tool(pulses) T_tool_cam (servo
    offsets and mount calibrated, e.g. by ``calibrate servos``), with the tag at its known place: the file then
    says where that camera is. A single tag's solvePnP rotation is good to a degree or two (its tilt trades
    against its position), which at 0.23 m is 4-8 mm on the table; a mount fitted over 30 poses is good to a few
    tenths of a degree. The observed corners check it (``reprojection_px``)."""
    from armsight.geometry.table_mapping import world_to_pixel
    from armsight.vision.apriltags import tag_object_points

    T_world_tool = forward_kinematics_pulses(pulses, profile).T_world_tool
    T_tc = np.asarray(T_tool_cam, dtype=float)
    T_wt = np.asarray(T_world_tag, dtype=float)
    T_cam_tag = invert_T(T_world_tool @ T_tc) @ T_wt
    px = world_to_pixel(tag_object_points(tag_size) @ T_wt[:3, :3].T + T_wt[:3, 3], camera, T_world_tool @ T_tc)
    err = float(np.sqrt(np.mean(np.sum((px - obs.corners) ** 2, axis=1))))
    transform = TransformConfig.from_tag_pose(T_cam_tag, T_wt[:3, 3], hand2cam_tf_matrix=T_tc)
    return ExtrinsicsResult(transform=transform, T_cam_tag=T_cam_tag, reprojection_px=err,
                            pulses=[int(round(float(p))) for p in pulses], T_world_tool=T_world_tool, hand_camera=T_tc,
                            observation=obs)


def move_and_settle(world, pulses: list[int] | tuple[int, ...], gripper: int | None = None, duration_s: float = 1.5,
                    settle_s: float = 0.5) -> list[int]:
    """Move the arm (through the world's servo bus), wait on the world's clock, read the pulses back."""
    profile = world.profile
    targets = [(sid, int(p)) for sid, p in zip(profile.arm_servo_ids, pulses, strict=True)]
    if gripper is not None:
        targets.append((profile.gripper.servo_id, int(gripper)))
    world.bus.move(duration_s, targets)
    world.clock.sleep(duration_s + settle_s)
    back = world.bus.read_positions(list(profile.arm_servo_ids))
    return [int(back[sid]) for sid in profile.arm_servo_ids]


def grab_frames(world, n: int, interval_s: float = 1 / 30) -> list[np.ndarray]:
    frames = []
    for _ in range(n):
        f = world.camera.read()
        if f is None:
            break
        frames.append(f.image)
        world.clock.sleep(interval_s)
    return frames


CAMERA_POSES = ("tag", "kinematics")


def run_extrinsics(world, tag_id: int = DEFAULT_TAG_ID, tag_size: float = DEFAULT_TAG_SIZE, frames: int = 10,
                   T_tool_cam: np.ndarray | None = None, T_world_tag: np.ndarray | None = None,
                   camera_pose: str = "tag", kinematics=None) -> ExtrinsicsResult:
    """Go to the observation pose, watch the tag for ``frames`` frames, solve: ``camera_pose`` "tag" (the
    vendor's: solvePnP on the tag) or "kinematics" (:func:`extrinsics_from_kinematics`).

    ``kinematics`` (a :class:`armsight.calibration.servos.CalibratedKinematics`, with "kinematics"): the camera
    where the calibrated arm stands on average when told the observation pose, not where it stopped this time:
    transform.yaml serves every later visit, and each stops somewhere else in the servos' deadband."""
    from armsight.calibration.tag_views import read_pulses

    if camera_pose not in CAMERA_POSES:
        raise ConfigError(f"use one of {', '.join(CAMERA_POSES)}", key="--camera-pose", value=camera_pose)
    profile = world.profile
    pulses = move_and_settle(world, profile.poses.observation, gripper=profile.gripper.open_pulse)
    obs = observe_tag(grab_frames(world, frames), tag_id, min_frames=min(3, frames))
    camera = world.camera_info
    if camera_pose == "kinematics":
        T_tc = profile.T_tool_cam if T_tool_cam is None else T_tool_cam
        T_wt = nominal_T_world_tag() if T_world_tag is None else T_world_tag
        if kinematics is not None:
            return extrinsics_from_kinematics(obs, camera, kinematics.expected_pulses(profile.poses.observation),
                                              tag_size, kinematics.profile, T_tc, T_wt)
        return extrinsics_from_kinematics(obs, camera, read_pulses(world), tag_size, profile, T_tc, T_wt)
    return extrinsics_from_observation(obs, camera, pulses, tag_size, profile, T_tool_cam, T_world_tag)


def tag_scene(seed: int = 0, realism: str = "nominal", arm_seed: int | None = None):
    """The simulated scene a tag calibration (extrinsics, hand-eye, servos) runs in: the calibration tag down on
    the work area, no blocks, no overview camera (a :class:`armsight.sim.scenario.ScenarioConfig`); at
    ``realism`` the arm is ``arm_seed``'s (default ``seed``'s)."""
    from armsight.sim.scenario import ScenarioConfig

    return ScenarioConfig(seed=seed, blocks=0, calibration_tag=True, overview_camera=False, realism=realism,
                          arm_seed=arm_seed)


def sim_tag_height(world) -> float:
    """Height of the simulated calibration tag's face above the table (0 off the simulator)."""
    pose = getattr(world.sim, "T_world_calibration_tag", None)
    return float(pose()[2, 3]) if pose is not None else 0.0
