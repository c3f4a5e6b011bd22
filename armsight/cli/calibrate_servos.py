"""the calibration tag at many poses -> servo zero offsets: armsight calibrate servos [--robot sim|board:PORT]

Visits the observation pose and poses far around it (each clear of the table, the base and the arm, with the
whole tag in view), finds the tag's corners at each, and fits the zero offsets of servos 1..4 with the camera
mount by least squares over the kinematic chain (servo 5's offset cannot be told from the mount's roll; servo 5
takes the fitted mount's roll, the mount assumed square, unless ``--roll-in-mount``). Writes
``servo_offsets.yaml`` (``--out``): the deviation per servo, in pulses, that the bus adds to every command
(the vendor's deviation unit); ``armsight run --config-dir DIR`` applies ``DIR/servo_offsets.yaml``.
The camera mount fitted with them is in the file too (``hand2cam_tf_matrix``, for ``calibrate extrinsics
--hand-eye FILE``): fitted with the tag at its known place over 30 poses it is steadier than ``calibrate
hand-eye``'s, which must also find the tag.
Prints the residual (RMS of the tag corners, pixels) before and after; under the simulator, the error against
the drawn offsets too.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from armsight.calibration.extrinsics import DEFAULT_TAG_ID, DEFAULT_TAG_SIZE, nominal_T_world_tag, sim_tag_height
from armsight.calibration.servos import run_servo_calibration
from armsight.cli._calibration_world import add_world_arguments, open_calibration_world, tag_scenario
from armsight.config.camera_info_file import load_camera_info
from armsight.config.servo_offsets_file import FILE_NAME, write_servo_offsets
from armsight.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_world_arguments(parser)
    parser.add_argument("--tag-id", type=int, default=DEFAULT_TAG_ID, help="calibration tag id (default 100)")
    parser.add_argument("--tag-size", type=float, default=DEFAULT_TAG_SIZE, help="black square's edge, m")
    parser.add_argument("--tag-height", type=float, default=None,
                        help="height of the tag's face above the table, m (default: the simulator's, else 0)")
    parser.add_argument("--intrinsics", type=Path, default=None,
                        help="camera_info YAML to solve with (default --camera-info's, else the world's)")
    parser.add_argument("--frames", type=int, default=3, help="frames per pose (default 3)")
    parser.add_argument("--roll-in-mount", action="store_true",
                        help="leave the wrist roll's offset in the mount (default: servo 5 takes the mount's roll, "
                             "the mount assumed square)")
    parser.add_argument("--out", type=Path, default=Path(FILE_NAME), help="YAML to write")
    parser.add_argument("--json", action="store_true", help="print JSON")


def main(args: argparse.Namespace) -> int:
    if args.frames < 1:
        raise ConfigError("need at least one frame", key="--frames", value=args.frames)
    camera = load_camera_info(args.intrinsics) if args.intrinsics is not None else None  # fail before moving
    world = open_calibration_world(args, tag_scenario(args))
    try:
        height = args.tag_height if args.tag_height is not None else (sim_tag_height(world) if world.is_sim else 0.0)
        fit, used = run_servo_calibration(world, nominal_T_world_tag(height), camera=camera, tag_id=args.tag_id,
                                          tag_size=args.tag_size, frames=args.frames,
                                          roll_in_servo5=not args.roll_in_mount)
        drawn = None
        if world.is_sim:  # the simulator knows its servos' true zero offsets
            errors = getattr(world.sim, "errors", None)
            drawn = dict(errors.robot.servo_offsets) if errors is not None else {}
    finally:
        world.close()
    summary = {
        "offsets_pulses": {str(k): round(v, 3) for k, v in fit.offsets.items()},
        "deviation": {str(k): v for k, v in fit.deviations.items()},
        "unobservable": fit.unobservable,
        "servo5_from_mount_roll": fit.roll_in_servo5,
        "residual_px": round(fit.residual_px, 4),
        "residual_before_px": round(fit.residual_before_px, 4),
        "views": fit.views,
        "link_deltas_mm": {k: round(v * 1000, 4) for k, v in fit.link_deltas_m.items()},
        "out": str(args.out),
    }
    write_servo_offsets(args.out, fit.deviations, extra={
        "estimate": {int(k): round(v, 3) for k, v in fit.offsets.items()}, "unobservable": fit.unobservable,
        # The mount fitted with the offsets (servo 5's roll in it): `calibrate extrinsics --hand-eye FILE` reads it.
        "hand2cam_tf_matrix": fit.T_tool_cam,
        # The link lengths fitted with them: `calibrate extrinsics --camera-pose kinematics` puts them in the chain.
        "link_deltas_m": {k: round(v, 7) for k, v in fit.link_deltas_m.items()},
        "residuals": {"residual_px": summary["residual_px"], "residual_before_px": summary["residual_before_px"],
                      "views": fit.views}, "poses": used})
    if drawn is not None:
        fitted = [s for s in fit.offsets if s not in fit.unobservable]
        err = [abs(fit.offsets[s] - drawn.get(s, 0)) for s in fitted]
        summary["sim_truth"] = {"drawn_pulses": {str(s): drawn.get(s, 0) for s in fit.offsets},
                                "abs_error_pulses": {str(s): round(e, 3) for s, e in zip(fitted, err, strict=True)},
                                "median_abs_error_pulses": round(float(np.median(err)), 3),
                                "servo5_abs_error_pulses": round(abs(fit.offsets[5] - drawn.get(5, 0)), 3)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{fit.views} poses: corners {fit.residual_before_px:.2f} px RMS with the nominal zeros, "
              f"{fit.residual_px:.3f} px after the fit")
        print("zero offsets (pulses): " + ", ".join(f"servo {s} {v:+.2f}" for s, v in fit.offsets.items())
              + (" (servo 5: the mount's roll, the mount taken as square)" if fit.roll_in_servo5 else
                 f" (servo {', '.join(map(str, fit.unobservable))}: not observable, left 0)"))
        if drawn is not None:
            t = summary["sim_truth"]
            print(f"against the simulator's drawn offsets {t['drawn_pulses']}: median error "
                  f"{t['median_abs_error_pulses']} pulses")
        print(f"wrote {args.out}")
    return 0
