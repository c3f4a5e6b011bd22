"""colour sorting success over simulated scenes: armsight eval sorting --seeds 20 --json

Each scene holds the catalogue's default sorting scene (each label ``scene_count`` times: with the shipped
catalogue 6 colour blocks, two of each colour, and 3 tag blocks; ``--config-dir`` may hold another
catalogue.yaml) at seeded random positions and yaws, some pairs touching. ``color_sorting`` runs on it as
``armsight run color_sorting`` would, then the simulator's ground truth is read:

- a block is placed correctly when it ends resting (still after another half second, on the table or on
  another block) inside the 4 x 4 cm square around its label's place position;
- knocked_out counts blocks that are neither placed correctly nor still inside the work area;
- sim_seconds_per_block is the simulated time from one block's placement to the next (from the start for
  the first); the median is over every placed block of every scene;
- servo_limit_s_per_block is, over the same stretches, the time the arm's moves would need with every servo
  at its top speed (the profile's max_speed_deg_per_s; each move from where the servos were when it was
  sent): a lower bound of the seconds per block, the rest being waits (looking, settling, gripping);
- deterministic: seed 0 run twice gives identical results (every final block pose and every app event);
- ``--realism LEVEL`` (each seed its own arm) adds ``failures``: blocks missed, grasps failed, unreachable,
  placements off and the app's pick-position error in mm; ``--calibrate`` runs the real arm's calibration
  workflow on each seed's arm first and sorts with its files, reporting the detection and localisation after
  every stage under ``stages`` (:mod:`armsight.eval.calibrated`);
- rss_mb_first_scene, rss_mb_last_scene: the process's resident memory after the first and after the last
  scene. Each scene is released before the next: the world is closed, the graph destroys its nodes, the
  workcell goes with its owner, the garbage collector takes the app's own cycles (a node and its
  callbacks) at once rather than at its next pass, and the C allocator hands its free pages back (glibc's
  ``malloc_trim``), so that the figure counts what a scene leaves behind, not what the allocator keeps cached
  from the busiest scene so far.
"""

from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import gc
import os
import resource
import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armsight.apps import load_app
from armsight.apps.flags import FlagContext, resolve
from armsight.bringup.launch import RunOptions, run_app
from armsight.bringup.world import WorldOptions, add_profile_argument, open_world
from armsight.config.catalogue import Catalogue, catalogue_for, default_catalogue
from armsight.figures import print_figures
from armsight.geometry.work_area import in_work_area
from armsight.robot.profile import RobotProfile
from armsight.sim.realism import add_realism_argument
from armsight.validate import Number, non_negative, positive

PLACE_HALF = 0.02  # the 4 x 4 cm square around a place position
REST_CHECK_S = 0.5
REST_MOVE_M = 0.001
REST_Z_TOL = 0.004
SCENE_DURATION = 150.0


@dataclass
class SceneResult:
    seed: int
    blocks: int
    placed_correctly: int
    knocked_out: int
    per_block_seconds: list[float]
    sim_seconds: float
    final: list[tuple[str, tuple[float, ...], float]]
    events: list[dict[str, Any]]
    servo_limit_seconds: list[float] = field(default_factory=list)  # per placed block, as per_block_seconds
    initial: list[Any] = field(default_factory=list)  # the true blocks at the start


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seeds", type=Number(int, lo=1), default=20, help="number of scenes (seeds 0..N-1)")
    parser.add_argument("--first-seed", type=non_negative(int), default=0)
    parser.add_argument("--touching-pairs", type=non_negative(int), default=2, help="touching pairs per scene")
    parser.add_argument("--duration", type=positive(), default=SCENE_DURATION, help="simulated seconds per scene")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--config-dir", type=Path, default=None,
                        help="folder with catalogue.yaml, lab_config.yaml, ... (the scene is its catalogue's)")
    add_profile_argument(parser)
    add_realism_argument(parser)
    parser.add_argument("--calibrate", action="store_true",
                        help="run the calibration workflow on each seed's arm first (with --realism; per-stage scores)")


def _app_settings(profile: RobotProfile, config_dir: Path | None = None) -> Any:
    from armsight.apps import color_sorting

    # As `armsight run color_sorting --profile NAME [--config-dir DIR]` has them with no other flags given.
    return load_app("color_sorting"), resolve(color_sorting.Settings(),
                                              FlagContext(config_dir=config_dir, profile=profile))


def run_scene(seed: int, touching_pairs: int, duration: float, spec: Any = None, settings: Any = None, *,
              profile: RobotProfile, catalogue: Catalogue | None = None, realism: str = "nominal",
              world_files: dict[str, Any] | None = None) -> SceneResult:
    """One scene: each catalogue label ``scene_count`` times (the shipped catalogue unless given);
    ``world_files``: WorldOptions' camera_info and servo_offsets (a calibrated arm's)."""

    if spec is None:
        spec, settings = _app_settings(profile)
    cat = catalogue if catalogue is not None else default_catalogue()
    scenario = scene_config(seed, touching_pairs, cat, realism)
    world = open_world(WorldOptions(profile=profile, robot="sim", seed=seed, scenario=scenario,
                                    **(world_files or {})))
    try:
        initial = list(world.sim.ground_truth().blocks)
        res = run_app(spec, settings, world, RunOptions(duration=duration, quiet=True))
        cell = world.sim
        before = cell.ground_truth().blocks
        cell.advance(REST_CHECK_S)
        after = cell.ground_truth().blocks
    finally:
        world.close()
    correct = knocked = 0
    final = []
    for b0, b1 in zip(before, after, strict=True):
        p = np.asarray(b1.position, dtype=float)
        final.append((b1.label, tuple(round(float(v), 6) for v in p), round(float(b1.yaw_deg), 4)))
        px, py, pz = cat[b1.label].place
        level = (p[2] - pz) / cat.block_size
        resting = (np.linalg.norm(p - np.asarray(b0.position)) < REST_MOVE_M
                   and abs(level - round(level)) * cat.block_size < REST_Z_TOL and round(level) >= 0)
        if resting and abs(p[0] - px) <= PLACE_HALF and abs(p[1] - py) <= PLACE_HALF:
            correct += 1
        elif not in_work_area(p[:2]):
            knocked += 1
    events = res.summary.get("results", [])
    per_block, servo_limit = [], []
    last = last_servo = 0.0
    for e in events:
        if e["result"] == "placed":
            per_block.append(round(e["t"] - last, 3))
            servo_limit.append(round(e["servo_limit_s"] - last_servo, 3))
        last, last_servo = e["t"], e["servo_limit_s"]
    return SceneResult(seed, len(after), correct, knocked, per_block, res.sim_seconds, final, events, servo_limit,
                       initial)


def scene_config(seed: int, touching_pairs: int, cat: Catalogue, realism: str = "nominal") -> Any:
    from armsight.sim.scenario import ScenarioConfig

    return ScenarioConfig(seed=seed, labels=cat.scene_labels(), touching_pairs=touching_pairs, catalogue=cat,
                          realism=realism)


def release_memory() -> None:
    """Collect the garbage, then give the C heap's free pages back to the system where glibc can."""
    gc.collect()
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        trim = libc.malloc_trim
    except (OSError, AttributeError):  # not glibc: nothing to hand back this way
        return
    trim(0)


def rss_mb() -> float:
    """Resident memory of this process now (MB); the peak where /proc is missing."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3


def evaluate(seeds: int, first_seed: int = 0, touching_pairs: int = 2, duration: float = SCENE_DURATION,
             progress: Any = None, *, profile: RobotProfile, config_dir: Path | None = None,
             realism: str = "nominal", calibrate: bool = False) -> dict[str, Any]:
    spec, settings = _app_settings(profile, config_dir)
    cat = catalogue_for(config_dir)
    scenes = []
    rss: list[float] = []
    arms = None
    if calibrate:
        from armsight.eval.calibrated import CalibratedArms

        arms = CalibratedArms(profile, realism)
    first: tuple[Any, Any, dict[str, Any] | None] = (spec, settings, None)
    try:
        for seed in range(first_seed, first_seed + seeds):
            run_spec, run_settings, files = spec, settings, None
            if arms is not None:  # this seed's arm calibrated, sorted with the files the workflow left
                stages = arms.calibrate(seed)
                arms.score_stages(stages, scene_config(seed, touching_pairs, cat, realism))
                run_spec, run_settings = _app_settings(profile, stages[-1].files["lab_config.yaml"].parent)
                files = stages[-1].world_files()
            r = run_scene(seed, touching_pairs, duration, run_spec, run_settings, profile=profile, catalogue=cat,
                          realism=realism, world_files=files)
            if seed == first_seed:
                first = (run_spec, run_settings, files)
            release_memory()
            rss.append(rss_mb())
            scenes.append(r)
            if progress is not None:
                progress(r)
        again = run_scene(first_seed, touching_pairs, duration, first[0], first[1], profile=profile, catalogue=cat,
                          realism=realism, world_files=first[2])
        stage_scores = arms.stages_dict() if arms is not None else None
    finally:
        if arms is not None:
            arms.close()
    blocks = sum(s.blocks for s in scenes)
    placed = sum(s.placed_correctly for s in scenes)
    per_block = [t for s in scenes for t in s.per_block_seconds]
    servo_limit = [t for s in scenes for t in s.servo_limit_seconds]
    out = {
        "scenes": len(scenes),
        "blocks": blocks,
        "placed_correctly": placed,
        "success_rate": round(placed / blocks, 4) if blocks else 0.0,
        "sim_seconds_per_block_median": round(statistics.median(per_block), 3) if per_block else None,
        "servo_limit_s_per_block": round(statistics.median(servo_limit), 3) if servo_limit else None,
        "knocked_out": sum(s.knocked_out for s in scenes),
        "deterministic": again.final == scenes[0].final and again.events == scenes[0].events,
        "rss_mb_first_scene": round(rss[0], 1) if rss else None,
        "rss_mb_last_scene": round(rss[-1], 1) if rss else None,
    }
    if realism != "nominal" or calibrate:
        from armsight.eval.calibrated import sorting_failures

        out["realism"] = realism
        out["calibrated"] = calibrate
        fails = [sorting_failures(s, s.initial) for s in scenes]
        errs = [e for f in fails for e in f.pop("pick_err_mm")]
        out["failures"] = {k: sum(f[k] for f in fails) for k in fails[0]} if fails else {}
        out["failures"]["pick_err_mm_median"] = round(statistics.median(errs), 3) if errs else None
        out["failures"]["pick_err_mm_p95"] = round(float(np.percentile(errs, 95)), 3) if errs else None
    if stage_scores is not None:
        out["stages"] = stage_scores
    return out


def main(args: argparse.Namespace) -> int:
    def progress(r: SceneResult) -> None:
        print(f"seed {r.seed}: {r.placed_correctly}/{r.blocks} placed correctly, {r.knocked_out} knocked out, "
              f"{r.sim_seconds:.1f} s simulated", file=sys.stderr, flush=True)

    print_figures(evaluate(args.seeds, args.first_seed, args.touching_pairs, args.duration, progress,
                           profile=args.profile, config_dir=args.config_dir, realism=args.realism,
                           calibrate=args.calibrate), args.json)
    return 0
