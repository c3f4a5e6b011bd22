"""several poses looking at the tag -> hand-camera transform: armsight calibrate hand-eye [--robot sim|board:PORT]

Visits the observation pose and a dozen poses around it (base yaw, wrist pitch and roll, reach) with the
calibration tag in view, solves cv2.calibrateHandEye (every OpenCV method, the most consistent kept), refines
it on the tag corners' reprojection error, writes ``hand2cam_tf_matrix`` (T_tool_cam, the camera in the
tool frame) with the residuals to ``--out``, and into ``--transform FILE`` too when given. Prints the
residuals: the tag's world position and orientation spread over the poses and the corners' RMS
reprojection error.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from armsight.calibration.extrinsics import DEFAULT_TAG_ID, DEFAULT_TAG_SIZE
from armsight.calibration.hand_eye import run_hand_eye
from armsight.cli._calibration_world import add_world_arguments, open_calibration_world, tag_scenario
from armsight.config.transform_file import read_transform, write_transform
from armsight.config.yaml_io import write_yaml
from armsight.errors import ConfigError
from armsight.geometry.transforms import rotation_angle_deg
from armsight.validate import OUT_FILE, Number, positive


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_world_arguments(parser)
    parser.add_argument("--tag-id", type=int, default=DEFAULT_TAG_ID, help="calibration tag id (default 100)")
    parser.add_argument("--tag-size", type=positive(), default=DEFAULT_TAG_SIZE, help="black square's edge, m")
    parser.add_argument("--frames", type=Number(int, lo=1), default=5, help="frames averaged per pose (default 5)")
    parser.add_argument("--out", type=OUT_FILE, default="hand_eye.yaml", help="YAML to write")
    parser.add_argument("--transform", type=Path, default=None, help="also set hand2cam_tf_matrix in this file")
    parser.add_argument("--json", action="store_true", help="print JSON")


def main(args: argparse.Namespace) -> int:
    if args.frames < 1:
        raise ConfigError("need at least one frame", key="--frames", value=args.frames)
    tf = read_transform(args.transform) if args.transform is not None else None  # fail before moving
    world = open_calibration_world(args, tag_scenario(args))
    try:
        res, used = run_hand_eye(world, args.tag_id, args.tag_size, args.frames)
        truth = None
        if world.is_sim:  # the simulator knows where its camera really is
            T_true = np.linalg.inv(world.sim.T_world_tool()) @ world.sim.T_world_cam()
            truth = {"translation_err_mm": round(float(np.linalg.norm(res.T_tool_cam[:3, 3] - T_true[:3, 3])) * 1000,
                                                 4),
                     "rotation_err_deg": round(rotation_angle_deg(res.T_tool_cam[:3, :3], T_true[:3, :3]), 4)}
    finally:
        world.close()
    residuals = res.residuals()
    write_yaml(args.out, {"hand2cam_tf_matrix": res.T_tool_cam, "residuals": residuals, "poses": used},
               header="armsight calibrate hand-eye: T_tool_cam, the camera's pose in the tool frame")
    if tf is not None:
        tf.hand2cam_tf_matrix = res.T_tool_cam
        write_transform(args.transform, tf)
    summary = {"hand2cam_tf_matrix": np.round(res.T_tool_cam, 6).tolist(), **residuals, "out": str(args.out)}
    if truth is not None:
        summary["sim_truth"] = truth
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{res.poses} poses, solver {res.method} then refined: tag position spread "
              f"{res.position_spread_mm:.3f} mm, rotation spread {res.rotation_spread_deg:.3f} deg, "
              f"reprojection {res.reprojection_px:.3f} px")
        t = res.T_tool_cam[:3, 3]
        print(f"camera in the tool frame: ({t[0]:.4f}, {t[1]:.4f}, {t[2]:.4f}) m")
        if truth is not None:
            print(f"against the simulator's mount: {truth['translation_err_mm']} mm, {truth['rotation_err_deg']} deg")
        print(f"wrote {args.out}")
    return 0
