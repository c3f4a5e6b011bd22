"""map a pixel onto a table-parallel plane: armsight geometry pixel-to-world --pixel U,V --height H ...

Two ways to know the camera pose:

- ``--transform FILE [--calibration FILE]``: the vendor's method at the observation pose (transform.yaml's
  tag extrinsics shifted by H, white_area_pose_world, then calibration.yaml's ``pixel`` correction), giving
  the vendor's numbers;
- ``--pulses P1,..,P5``: forward kinematics of those servo pulses and the hand-camera transform (the
  robot profile's, or ``--hand-eye FILE``), then the exact ray-plane intersection with z = H.

Prints ``{"world": [x, y, z]}`` with ``--json``, else one line.
"""

from __future__ import annotations

import argparse
import json

from armsight.bringup.world import add_profile_argument
from armsight.cli._kinematics_args import numbers
from armsight.config.calibration_file import read_calibration
from armsight.config.camera_info_file import load_camera_info
from armsight.config.transform_file import read_hand_camera, read_transform
from armsight.errors import ConfigError
from armsight.geometry.table_mapping import TableMapping, VendorTableMapping
from armsight.robot.kinematics import camera_pose_pulses


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--pixel", required=True, metavar="U,V", help="pixel (OpenCV convention)")
    parser.add_argument("--height", type=float, default=0.0, help="plane height above the table, m (0.03: cube top)")
    parser.add_argument("--camera-info", default=None, metavar="FILE",
                        help="camera_info YAML (default: the simulated wrist camera)")
    pose = parser.add_mutually_exclusive_group(required=True)
    pose.add_argument("--transform", metavar="FILE", help="transform.yaml: the vendor's method")
    pose.add_argument("--pulses", metavar="P1,..,P5", help="arm pulses: forward kinematics")
    parser.add_argument("--calibration", metavar="FILE", help="calibration.yaml (with --transform)")
    parser.add_argument("--hand-eye", metavar="FILE", help="YAML with hand2cam_tf_matrix (with --pulses)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    add_profile_argument(parser)


def main(args: argparse.Namespace) -> int:
    u, v = numbers(args.pixel, 2, "--pixel")
    camera = load_camera_info(args.camera_info)
    if args.transform is not None:
        if args.hand_eye is not None:
            raise ConfigError("--hand-eye goes with --pulses", key="--hand-eye", value=args.hand_eye)
        cal = read_calibration(args.calibration) if args.calibration else None
        world = VendorTableMapping(camera, read_transform(args.transform), cal).pixel_to_world([u, v], args.height)
    else:
        if args.calibration is not None:
            raise ConfigError("--calibration goes with --transform", key="--calibration", value=args.calibration)
        pulses = numbers(args.pulses, 5, "--pulses")
        T_tool_cam = read_hand_camera(args.hand_eye) if args.hand_eye else None
        T_world_cam = camera_pose_pulses(pulses, args.profile, T_tool_cam=T_tool_cam)
        world = TableMapping(camera, T_world_cam).pixel_to_world([u, v], args.height)
    if not all(map(lambda x: x == x, world)):  # NaN: the ray never meets the plane
        raise ConfigError("the pixel's ray does not meet the plane in front of the camera", key="--pixel",
                          value=args.pixel)
    xyz = [round(float(c), 6) for c in world]
    if args.json:
        print(json.dumps({"world": xyz}))
    else:
        print(f"world x={xyz[0]:.4f} y={xyz[1]:.4f} z={xyz[2]:.4f} m")
    return 0
