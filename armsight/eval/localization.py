"""pixel-to-world error over simulated scenes: armsight eval localization --seeds 20 --json

1. ``calibrate extrinsics`` in the simulator (the calibration tag switched on, no blocks): transform.yaml.
2. For each seed a layout of ``--blocks`` blocks (colours and tag blocks; light and shade variation and
   sensor noise on): at the observation pose the vision package's sorting detector finds each block's
   top-face centre pixel (given the calibrated camera pose), and the pixel is mapped to the world on the
   plane of the block tops (z = 0.03) with the calibrated transform (:class:`TableMapping.from_transform`,
   the exact ray-plane intersection).
3. Each detection is matched to the nearest true block of its label (within ``--gate`` m); the error is
   the horizontal distance to that block's true centre.

Reported: ``blocks`` (matched), ``median_err_mm``, ``p95_err_mm``, ``max_err_mm``, ``naive_median_err_mm``
(the same pixels mapped onto the table plane z = 0, no height correction), and beside them
``vendor_median_err_mm`` / ``vendor_p95_err_mm`` (the vendor's method on the same transform.yaml),
``missed`` (true blocks without a detection), ``extra`` (detections without a block) and the calibration's
reprojection error.

``--realism LEVEL --calibrate``: each layout's seed draws its own arm, the real arm's calibration workflow runs
on it first (:mod:`armsight.eval.calibrated`), and the apps' detector with the workflow's files is scored after
every stage (``stages``: uncalibrated, intrinsics, servos, extrinsics, offsets, colors); the top-level figures
are the last stage's.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from armsight.config.catalogue import default_catalogue
from armsight.errors import ConfigError
from armsight.robot.profile import RobotProfile
from armsight.validate import Number

if TYPE_CHECKING:
    from armsight.sim.scenario import ScenarioConfig

BLOCK_TOP = default_catalogue().block_size  # the cubes' top faces
SEED_BASE = 7000
# Seeds tried for every layout asked for, and a few more: a layout that does not fit is rare (none in the first
# hundreds at 6 blocks), so running out means something other than bad luck; better an error than a hang.
SEED_TRIES_PER_SCENE = 4
SEED_TRIES_EXTRA = 20

Opened = TypeVar("Opened")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seeds", type=Number(int, lo=1), default=20, help="simulated layouts (default 20)")
    parser.add_argument("--blocks", type=Number(int, lo=1), default=6, help="blocks per layout (default 6)")
    parser.add_argument("--seed-base", type=int, default=SEED_BASE, help="first layout's seed")
    parser.add_argument("--gate", type=float, default=0.02, help="match gate, m (default 0.02)")
    parser.add_argument("--clean", action="store_true", help="no light/shade variation, no sensor noise")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--calibrate", action="store_true",
                        help="run the calibration workflow on each layout's arm first (with --realism; per-stage "
                             "scores)")
    from armsight.bringup.world import add_profile_argument
    from armsight.sim.realism import add_realism_argument

    add_profile_argument(parser)
    add_realism_argument(parser)


def _stats(errs: list[float]) -> tuple[float, float, float]:
    a = np.asarray(errs, dtype=float) * 1000
    if len(a) == 0:
        return float("nan"), float("nan"), float("nan")
    return float(np.median(a)), float(np.percentile(a, 95)), float(a.max())


def fitting_scenes(seeds: int, blocks: int, seed_base: int, variation: bool, realism: str,
                   open_scene: Callable[[ScenarioConfig], Opened]) -> Iterator[tuple[ScenarioConfig, Opened]]:
    """The first ``seeds`` layouts from ``seed_base`` on that fit the work area, each with what ``open_scene``
    made of it: a layout that does not fit raises ConfigError there, and the next seed is tried."""
    from armsight.sim.scenario import ScenarioConfig

    def scenario(seed: int) -> ScenarioConfig:
        return ScenarioConfig(seed=seed, blocks=blocks, light_variation=variation, shade_variation=variation,
                              sensor_noise=variation, overview_camera=False, realism=realism)

    scenario(seed_base).validate()  # a bad --blocks or --realism is no layout that does not fit: fail now
    found = 0
    tries = SEED_TRIES_PER_SCENE * seeds + SEED_TRIES_EXTRA
    for seed in range(seed_base, seed_base + tries):
        if found == seeds:
            return
        s = scenario(seed)
        try:
            opened = open_scene(s)
        except ConfigError:  # a layout that does not fit the work area: the next seed
            continue
        found += 1
        yield s, opened
    if found < seeds:
        raise ConfigError(f"only {found} of the first {tries} layouts fit the work area", key="--seeds/--blocks",
                          value=(seeds, blocks))


def calibrate_in_sim(seed: int = 0, *, profile: RobotProfile):
    """What ``armsight calibrate extrinsics`` does under the simulator; returns its result."""
    from armsight.bringup.world import WorldOptions, open_world
    from armsight.calibration.extrinsics import nominal_T_world_tag, run_extrinsics, sim_tag_height, tag_scene

    world = open_world(WorldOptions(profile=profile, robot="sim", scenario=tag_scene(seed)))
    try:
        return run_extrinsics(world, T_world_tag=nominal_T_world_tag(sim_tag_height(world)))
    finally:
        world.close()


def evaluate_calibrated(seeds: int = 20, blocks: int = 6, seed_base: int = SEED_BASE, gate: float = 0.02,
                        variation: bool = True, *, profile: RobotProfile, realism: str = "realistic",
                        progress=None) -> dict:
    """Each layout's arm calibrated by the workflow, then scored after every stage."""
    from armsight.eval.calibrated import CalibratedArms
    from armsight.sim.scenario import layout_blocks

    arms = CalibratedArms(profile, realism)
    scenes = 0
    try:
        for scenario, _ in fitting_scenes(seeds, blocks, seed_base, variation, realism, layout_blocks):
            scenes += 1
            arms.calibrate(scenario.seed)
            arms.score_stages(arms.last_stages, scenario, gate)
            if progress is not None:
                progress(scenario.seed, arms.tallies["colors"])
        stages = arms.stages_dict()
    finally:
        arms.close()
    final = stages["colors"]
    e = np.asarray(arms.tallies["colors"].errors) * 1000
    return {"blocks": final["blocks"], "median_err_mm": final["median_err_mm"], "p95_err_mm": final["p95_err_mm"],
            "max_err_mm": round(float(e.max()), 3) if len(e) else None, "missed": final["missed"],
            "extra": final["extra"], "scenes": scenes, "realism": realism, "calibrated": True, "stages": stages}


def evaluate(seeds: int = 20, blocks: int = 6, seed_base: int = SEED_BASE, gate: float = 0.02,
             variation: bool = True, *, profile: RobotProfile, realism: str = "nominal") -> dict:
    from armsight.bringup.world import WorldOptions, open_world
    from armsight.calibration.extrinsics import grab_frames, move_and_settle
    from armsight.calibration.offsets import block_top_pixels, match_nearest
    from armsight.geometry.table_mapping import TableMapping, VendorTableMapping
    from armsight.vision.sorting_detector import SortingDetector

    cal = calibrate_in_sim(profile=profile)
    transform = cal.transform
    detector = SortingDetector()
    errs: list[float] = []
    naive: list[float] = []
    vendor: list[float] = []
    missed = extra = scenes = 0

    def open_scene(scenario: ScenarioConfig):
        return open_world(WorldOptions(profile=profile, robot="sim", scenario=scenario))

    for _, world in fitting_scenes(seeds, blocks, seed_base, variation, realism, open_scene):
        scenes += 1
        try:
            move_and_settle(world, world.profile.poses.observation, gripper=world.profile.gripper.open_pulse)
            image = grab_frames(world, 1)[0]
            truth = world.sim.ground_truth().blocks
        finally:
            world.close()
        camera = world.camera_info
        exact = TableMapping.from_transform(camera, transform)
        vend = VendorTableMapping(camera, transform)
        found = block_top_pixels(image, camera, transform.T_world_cam, detector)
        for label in {b.label for b in truth} | {lab for lab, _ in found}:
            true_xy = np.array([b.position for b in truth if b.label == label]).reshape(-1, 3)
            px = np.array([p for lab, p in found if lab == label]).reshape(-1, 2)
            mapped = exact.pixel_to_world(px, BLOCK_TOP) if len(px) else np.zeros((0, 3))
            pairs = match_nearest(mapped, true_xy, gate)
            missed += len(true_xy) - len(pairs)
            extra += len(px) - len(pairs)
            if not pairs:
                continue
            i, j = map(list, zip(*pairs, strict=True))
            t = true_xy[j, :2]
            errs.extend(np.linalg.norm(mapped[i, :2] - t, axis=1))
            naive.extend(np.linalg.norm(exact.pixel_to_world(px[i], 0.0)[:, :2] - t, axis=1))
            vendor.extend(np.linalg.norm(vend.pixel_to_world(px[i], BLOCK_TOP)[:, :2] - t, axis=1))
    med, p95, mx = _stats(errs)
    vmed, vp95, _ = _stats(vendor)
    return {
        "blocks": len(errs),
        "median_err_mm": round(med, 3),
        "p95_err_mm": round(p95, 3),
        "max_err_mm": round(mx, 3),
        "naive_median_err_mm": round(_stats(naive)[0], 3),
        "vendor_median_err_mm": round(vmed, 3),
        "vendor_p95_err_mm": round(vp95, 3),
        "missed": missed,
        "extra": extra,
        "scenes": scenes,
        "calibration_reprojection_px": round(cal.reprojection_px, 4),
        **({"realism": realism} if realism != "nominal" else {}),
    }


def main(args: argparse.Namespace) -> int:
    if args.seeds < 1 or args.blocks < 1:
        raise ConfigError("need at least one seed and one block", key="--seeds/--blocks",
                          value=(args.seeds, args.blocks))
    if args.calibrate:
        import sys

        def progress(seed: int, tally) -> None:
            print(f"layout {seed}: calibrated and scored; {len(tally.errors)} blocks so far", file=sys.stderr,
                  flush=True)

        res = evaluate_calibrated(args.seeds, args.blocks, args.seed_base, args.gate, variation=not args.clean,
                                  profile=args.profile, realism=args.realism, progress=progress)
    else:
        res = evaluate(args.seeds, args.blocks, args.seed_base, args.gate, variation=not args.clean,
                       profile=args.profile, realism=args.realism)
    print(json.dumps(res) if args.json else summary_line(res))
    return 0


def summary_line(res: dict) -> str:
    """The result in one line: beside the figures, the calibrated run's median after each stage, or the plain
    run's naive and vendor medians (the calibrated run has none)."""
    line = (f"{res['blocks']} blocks in {res['scenes']} scenes: median {res['median_err_mm']} mm, "
            f"p95 {res['p95_err_mm']} mm, max {res['max_err_mm']} mm")
    if "stages" in res:
        return line + "; median by stage: " + ", ".join(f"{name} {st['median_err_mm']} mm"
                                                        for name, st in res["stages"].items())
    return (line + f"; without the height correction median {res['naive_median_err_mm']} mm; the vendor's method "
            f"median {res['vendor_median_err_mm']} mm")
