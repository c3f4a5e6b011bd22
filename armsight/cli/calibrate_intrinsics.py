"""chessboard intrinsics -> camera_info YAML: armsight calibrate intrinsics --images DIR --board 9x6 --square 0.025

Finds the board's inner corners in every image of DIR, runs cv2.calibrateCamera (plumb-bob distortion),
writes a ROS camera_info YAML and prints the RMS reprojection error. ``--render-views N`` first fills DIR
with N views of the board rendered through a camera model (the simulated camera's unless
``--camera-info`` is given); the simulator has no chessboard of its own.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2

from armsight.calibration.chessboard import Board, render_views
from armsight.calibration.intrinsics import calibrate_intrinsics_folder
from armsight.config.camera_info_file import load_camera_info, write_camera_info_file
from armsight.geometry.camera_model import CameraModel


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--images", required=True, type=Path, metavar="DIR", help="folder of chessboard images")
    parser.add_argument("--board", default="9x6", help="inner corners COLSxROWS (default 9x6)")
    parser.add_argument("--square", type=float, default=0.025, help="square edge in metres (default 0.025)")
    parser.add_argument("--out", type=Path, default=Path("camera_info.yaml"), help="camera_info YAML to write")
    parser.add_argument("--camera-name", default="depth_cam", help="camera_name in the YAML")
    parser.add_argument("--render-views", type=int, default=0, metavar="N",
                        help="first render N views of the board into DIR (synthetic, for trying it out)")
    parser.add_argument("--camera-info", default=None, help="camera model for --render-views (default: sim)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the rendered views' poses")
    parser.add_argument("--json", action="store_true", help="print JSON")


def main(args: argparse.Namespace) -> int:
    board = Board.parse(args.board, args.square)
    if args.render_views > 0:
        cam = CameraModel.from_camera_info(load_camera_info(args.camera_info))
        args.images.mkdir(parents=True, exist_ok=True)
        for i, img in enumerate(render_views(cam, board, args.render_views, args.seed)):
            cv2.imwrite(str(args.images / f"view_{i:03d}.png"), img)
    res = calibrate_intrinsics_folder(args.images, board)
    header = (f"armsight calibrate intrinsics: {len(res.used)} views of a {board.cols}x{board.rows} board, "
              f"{board.square} m squares; RMS reprojection error {res.rms_px:.4f} px")
    write_camera_info_file(args.out, res.camera.to_camera_info(), camera_name=args.camera_name, header=header)
    K = res.camera.K
    summary = {"rms_px": round(res.rms_px, 5), "views_used": len(res.used), "views_skipped": res.skipped,
               "fx": round(K[0, 0], 4), "fy": round(K[1, 1], 4), "cx": round(K[0, 2], 4), "cy": round(K[1, 2], 4),
               "D": [round(float(d), 6) for d in res.camera.D], "out": str(args.out)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"RMS reprojection error: {res.rms_px:.4f} px over {len(res.used)} views "
              f"({len(res.skipped)} without the board)")
        print(f"fx={summary['fx']} fy={summary['fy']} cx={summary['cx']} cy={summary['cy']} D={summary['D']}")
        print(f"wrote {args.out}")
    return 0
