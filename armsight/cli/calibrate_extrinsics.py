"""calibration tag at the observation pose -> transform.yaml: armsight calibrate extrinsics [--robot sim|board:PORT]

Moves the arm to the observation pose, detects the calibration tag (tag36h11, default id 100 and 0.05 m
as in the simulator; the vendor's sheet may carry id 1 at 0.025 m) at the work-area centre in several
frames, solves its pose (solvePnP) and writes transform.yaml in the vendor's format: ``extristric``,
``corners``, ``white_area_pose_world`` (through forward kinematics and the hand-camera transform),
``white_area_pose_cam``, plus our estimate of the hand-camera transform as ``hand2cam_tf_matrix``. Keys of
an existing file that we do not write (``plane``, ...) are kept. Under the simulator the scene has the
calibration tag switched on and no blocks.
"""

from __future__ import annotations

import argparse
import json

from armsight.calibration.extrinsics import (
    CAMERA_POSES,
    DEFAULT_TAG_ID,
    DEFAULT_TAG_SIZE,
    nominal_T_world_tag,
    run_extrinsics,
    sim_tag_height,
)
from armsight.cli._calibration_world import add_world_arguments, open_calibration_world, tag_scenario
from armsight.config.transform_file import read_hand_camera, read_transform, write_transform
from armsight.errors import ConfigError
from armsight.validate import OUT_FILE, Number, positive


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_world_arguments(parser)
    parser.add_argument("--tag-id", type=int, default=DEFAULT_TAG_ID, help="calibration tag id (default 100)")
    parser.add_argument("--tag-size", type=positive(), default=DEFAULT_TAG_SIZE,
                        help="black square's edge, m (default 0.05)")
    parser.add_argument("--tag-height", type=float, default=None,
                        help="height of the tag's face above the table, m (default 0; the simulator's own)")
    parser.add_argument("--frames", type=Number(int, lo=1), default=10, help="frames to average (default 10)")
    parser.add_argument("--hand-eye", default=None, metavar="FILE",
                        help="hand2cam_tf_matrix for white_area_pose_world (default: the robot profile's mount)")
    parser.add_argument("--camera-pose", choices=CAMERA_POSES, default="tag",
                        help="the camera at the observation pose from solvePnP on the tag (the vendor's, default) or "
                             "from the arm's kinematics and --hand-eye's mount with the tag at its known place "
                             "(after calibrate servos)")
    parser.add_argument("--out", type=OUT_FILE, default="transform.yaml", help="transform.yaml to write")
    parser.add_argument("--json", action="store_true", help="print JSON")


def main(args: argparse.Namespace) -> int:
    if args.frames < 1:
        raise ConfigError("need at least one frame", key="--frames", value=args.frames)
    T_tool_cam = read_hand_camera(args.hand_eye) if args.hand_eye else None
    kinematics = None
    if args.hand_eye and args.camera_pose == "kinematics":
        from armsight.calibration.servos import calibrated_kinematics
        from armsight.config.yaml_io import read_yaml

        doc = read_yaml(args.hand_eye)
        if isinstance(doc, dict) and "deviation" in doc:  # calibrate servos' file: its links and offsets too
            kinematics = calibrated_kinematics(args.hand_eye, args.profile)
    world = open_calibration_world(args, tag_scenario(args))
    try:
        height = args.tag_height if args.tag_height is not None else (sim_tag_height(world) if world.is_sim else 0.0)
        res = run_extrinsics(world, args.tag_id, args.tag_size, args.frames, T_tool_cam=T_tool_cam,
                             T_world_tag=nominal_T_world_tag(height), camera_pose=args.camera_pose,
                             kinematics=kinematics)
    finally:
        world.close()
    cfg = res.transform
    if args.out.exists():
        try:
            old = read_transform(args.out)
            cfg.extra = {**old.extra, **cfg.extra}
            cfg.plane = old.plane if cfg.plane is None else cfg.plane
        except ConfigError:
            pass  # an unreadable old file is replaced
    write_transform(args.out, cfg, header=(
        f"armsight calibrate extrinsics: tag {args.tag_id} ({args.tag_size} m) over {res.observation.frames} frames "
        f"at pulses {res.pulses}; reprojection {res.reprojection_px:.3f} px"))
    summary = {**res.summary(), "out": str(args.out)}
    if args.json:
        print(json.dumps(summary))
    else:
        t = summary["tag_in_camera_m"]
        print(f"tag {args.tag_id} in the camera at ({t[0]:.4f}, {t[1]:.4f}, {t[2]:.4f}) m, reprojection "
              f"{summary['reprojection_px']} px over {summary['frames']} frames")
        w = summary["white_area_world_m"]
        print(f"white area centre in the world: ({w[0]:.4f}, {w[1]:.4f}, {w[2]:.4f}) m")
        print(f"wrote {args.out}")
    return 0
