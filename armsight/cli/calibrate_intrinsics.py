"""chessboard intrinsics -> camera_info YAML: armsight calibrate intrinsics --images DIR --board 9x6 --square 0.025

Finds the board's inner corners in every image of DIR (photos from the real camera), runs
cv2.calibrateCamera (plumb-bob distortion), writes a ROS camera_info YAML and prints the RMS reprojection
error. ``--render-views N`` instead takes N views of the simulator's chessboard plate with its wrist camera
(MuJoCo renders; ``--lens-distortion`` through the simulated USB lens) and also writes them into DIR when
``--images`` is given.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2

from armsight.bringup.world import add_profile_argument
from armsight.calibration.chessboard import Board, render_sim_views
from armsight.calibration.intrinsics import calibrate_intrinsics, calibrate_intrinsics_folder, intrinsics_error
from armsight.config.camera_info_file import write_camera_info_file
from armsight.errors import ConfigError
from armsight.sim.realism import add_realism_argument
from armsight.validate import OUT_FILE, non_negative, positive


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--images", type=Path, default=None, metavar="DIR",
                        help="folder of chessboard photos (with --render-views: where to save the renders)")
    parser.add_argument("--board", default="9x6", help="inner corners COLSxROWS (default 9x6)")
    parser.add_argument("--square", type=positive(), default=0.025, help="square edge in metres (default 0.025)")
    parser.add_argument("--out", type=OUT_FILE, default="camera_info.yaml", help="camera_info YAML to write")
    parser.add_argument("--camera-name", default="depth_cam", help="camera_name in the YAML")
    parser.add_argument("--render-views", type=non_negative(int), default=0, metavar="N",
                        help="calibrate on N views of the simulator's chessboard, rendered by its wrist camera")
    parser.add_argument("--lens-distortion", action="store_true",
                        help="with --render-views: render through the simulated USB lens")
    parser.add_argument("--fix-k3", action="store_true",
                        help="hold the third radial coefficient at 0 (a webcam lens; steadier at the image corners)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the rendered views' board poses (and of the arm's camera, with --realism)")
    parser.add_argument("--json", action="store_true", help="print JSON")
    add_profile_argument(parser)
    add_realism_argument(parser)


def main(args: argparse.Namespace) -> int:
    board = Board.parse(args.board, args.square)
    truth = None
    if args.realism != "nominal" and args.render_views == 0:
        raise ConfigError("--realism is the simulator's; with photos give no --realism (or --render-views N)",
                          key="--realism", value=args.realism)
    if args.render_views > 0:
        if args.render_views < 3:
            raise ConfigError("need at least 3 views", key="--render-views", value=args.render_views)
        views, truth = render_sim_views(board, args.render_views, args.seed, lens_distortion=args.lens_distortion,
                                       profile=args.profile, realism=args.realism)
        if args.images is not None:
            args.images.mkdir(parents=True, exist_ok=True)
            for name, img, _ in views:
                cv2.imwrite(str(args.images / f"{name}.png"), img)
        lens = "USB lens distortion" if args.lens_distortion else "pinhole"
        if args.realism != "nominal":
            lens = f"{args.realism} camera"
        source = f"rendered by the simulator's wrist camera (MuJoCo, {lens}, seed {args.seed})"
        res = calibrate_intrinsics([(name, img) for name, img, _ in views], board, fix_k3=args.fix_k3)
    elif args.images is not None:
        source = f"photos in {args.images}"
        res = calibrate_intrinsics_folder(args.images, board, fix_k3=args.fix_k3)
    else:
        raise ConfigError("give --images DIR (photos) or --render-views N (the simulator)", key="--images",
                          value=None)
    header = (f"armsight calibrate intrinsics: {len(res.used)} views of a {board.cols}x{board.rows} board, "
              f"{board.square} m squares, {source}; RMS reprojection error {res.rms_px:.4f} px")
    write_camera_info_file(args.out, res.camera, camera_name=args.camera_name, header=header)
    K = res.camera.K
    summary = {"source": "sim" if truth is not None else "images", "rms_px": round(res.rms_px, 5),
               "views_used": len(res.used), "views_skipped": res.skipped,
               "views_rejected": res.rejected,
               "fx": round(K[0, 0], 4), "fy": round(K[1, 1], 4), "cx": round(K[0, 2], 4), "cy": round(K[1, 2], 4),
               "D": [round(float(d), 6) for d in res.camera.D], "out": str(args.out)}
    if truth is not None:
        summary["sim_K"] = {"fx": round(truth.fx, 4), "fy": round(truth.fy, 4), "cx": round(truth.cx, 4),
                            "cy": round(truth.cy, 4)}
        summary["sim_D"] = [round(float(d), 6) for d in truth.D]
        summary["sim_truth"] = intrinsics_error(res.camera, truth)
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"views: {source}")
        print(f"RMS reprojection error: {res.rms_px:.4f} px over {len(res.used)} views "
              f"({len(res.skipped)} without the board, {len(res.rejected)} left out as outliers)")
        print(f"fx={summary['fx']} fy={summary['fy']} cx={summary['cx']} cy={summary['cy']} D={summary['D']}")
        if truth is not None:
            print(f"simulator's camera: fx={truth.fx:g} fy={truth.fy:g} cx={truth.cx:g} cy={truth.cy:g} "
                  f"D={summary['sim_D']}")
        print(f"wrote {args.out}")
    return 0
