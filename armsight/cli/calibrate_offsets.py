"""blocks at known points -> calibration.yaml: armsight calibrate offsets [--robot sim|board:PORT]

At the observation pose, detects the blocks' top faces, maps them with the vendor's method (transform.yaml,
plane at the block top, no correction), matches them to the known points and fits per axis
``true = scale * mapped + offset``; writes calibration.yaml with that ``pixel`` section, keeping the
``kinematics`` and ``depth`` sections of ``--calibration`` (default: identity). Under the simulator the
known points are the blocks' true centres in ``--scenes`` seeded layouts; on the real arm give them with
``--known "x,y;x,y;..."`` (block centres in metres, world frame).

With two or more layouts the correction is checked on each layout left out (fitted on the others,
:func:`armsight.calibration.offsets.heldout_check`) and written only if it brings the held-out blocks closer;
else calibration.yaml's ``pixel`` stays the identity and the summary says ``applied: false``.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from armsight.calibration.offsets import fit_axis_correction, heldout_check, match_nearest, measure_blocks
from armsight.cli._calibration_world import add_world_arguments, open_calibration_world
from armsight.config.calibration_file import read_calibration, write_calibration
from armsight.config.catalogue import default_catalogue
from armsight.config.transform_file import read_transform
from armsight.errors import ConfigError
from armsight.validate import OUT_FILE, Number

BLOCK_TOP = default_catalogue().block_size  # the cubes' top faces


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_world_arguments(parser)
    parser.add_argument("--transform", default=None, help="transform.yaml (default: the shipped one)")
    parser.add_argument("--calibration", default=None, help="calibration.yaml whose other sections to keep")
    parser.add_argument("--known", default=None, metavar="X,Y;X,Y", help="known block centres (real arm)")
    parser.add_argument("--scenes", type=Number(int, lo=1), default=3, help="simulated layouts to use (default 3)")
    parser.add_argument("--blocks", type=Number(int, lo=1), default=8, help="blocks per simulated layout (default 8)")
    parser.add_argument("--no-scale", action="store_true", help="fit offsets only (scale stays 1)")
    parser.add_argument("--out", type=OUT_FILE, default="calibration.yaml", help="calibration.yaml to write")
    parser.add_argument("--json", action="store_true", help="print JSON")


def _known(text: str) -> np.ndarray:
    try:
        pts = [[float(v) for v in p.split(",")] for p in text.split(";") if p.strip()]
    except ValueError:
        raise ConfigError("expected X,Y;X,Y;... in metres", key="--known", value=text) from None
    if not pts or any(len(p) != 2 for p in pts):
        raise ConfigError("expected X,Y;X,Y;... in metres", key="--known", value=text)
    return np.array([[x, y, BLOCK_TOP] for x, y in pts])


def main(args: argparse.Namespace) -> int:
    transform = read_transform(args.transform)
    base = read_calibration(args.calibration)
    measured, known = [], []
    layouts: list[tuple[np.ndarray, np.ndarray]] = []

    def observe(world, truth: np.ndarray) -> None:
        try:
            found = measure_blocks(world, transform, BLOCK_TOP)
        finally:
            world.close()
        m = np.array([p for _, p in found]).reshape(-1, 3)
        pairs = match_nearest(m, truth)
        for i, j in pairs:
            measured.append(m[i])
            known.append(truth[j])
        layouts.append((m[[i for i, _ in pairs]], truth[[j for _, j in pairs]]))

    if args.robot == "sim":
        from armsight.sim.scenario import ScenarioConfig

        if args.known is not None:
            raise ConfigError("under the simulator the known points are its ground truth; drop --known",
                              key="--known", value=args.known)
        for k in range(args.scenes):
            # Each layout its own, the arm the same (--seed's) at every --realism level.
            world = open_calibration_world(args, ScenarioConfig(seed=args.seed + k, blocks=args.blocks,
                                                                overview_camera=False, realism=args.realism,
                                                                arm_seed=args.seed))
            observe(world, np.array([[*b.position[:2], BLOCK_TOP] for b in world.sim.ground_truth().blocks]))
    else:
        if args.known is None:
            raise ConfigError("on the real arm say where the blocks are", key="--known")
        truth = _known(args.known)
        observe(open_calibration_world(args), truth)
    fit = fit_axis_correction(np.array(measured).reshape(-1, 3), np.array(known).reshape(-1, 3),
                              fit_scale=not args.no_scale)
    check = heldout_check(layouts, fit_scale=not args.no_scale)
    applied = check is None or check.helps
    if applied:
        base.pixel = fit.correction
    else:
        from armsight.geometry.axis_correction import AxisCorrection

        base.pixel = AxisCorrection()
    verdict = "" if check is None else (f"; held out {check.before_mm:.3f} mm without, {check.after_mm:.3f} mm with"
                                        + ("" if applied else ": not applied"))
    write_calibration(args.out, base, header=(
        f"armsight calibrate offsets: {fit.pairs} blocks; RMS {fit.rms_before_mm:.3f} mm before, "
        f"{fit.rms_after_mm:.3f} mm after the pixel correction{verdict}"))
    summary = {"blocks": fit.pairs, "rms_before_mm": round(fit.rms_before_mm, 4),
               "rms_after_mm": round(fit.rms_after_mm, 4), "applied": applied,
               **({"heldout": check.as_dict()} if check is not None else {}),
               "pixel": {"offset": [round(float(v), 6) for v in base.pixel.offset],
                         "scale": [round(float(v), 6) for v in base.pixel.scale]}, "out": str(args.out)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{fit.pairs} blocks: RMS {fit.rms_before_mm:.3f} mm before, {fit.rms_after_mm:.3f} mm after{verdict}")
        print(f"pixel offset {summary['pixel']['offset']} scale {summary['pixel']['scale']}; wrote {args.out}")
    return 0
