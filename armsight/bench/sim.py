"""physics steps/s, render time, real-time factor with the camera

``realtime_factor_with_camera`` is simulated seconds per wall second while the arm moves between the course's
poses and the wrist camera renders a frame every 1/30 s of simulated time. The run gets the cores a simulated
run gets (``--threads``, default every CPU this process may use): the software rasteriser (llvmpipe) splits
each frame's tiles over that many threads, which is most of a frame's time. ``--threads 1`` pins the process
to one core and llvmpipe to one thread: what one run costs when every other core is busy.
"""

from __future__ import annotations

import argparse
import os
import time

from armsight.figures import print_figures
from armsight.robot.profile import RobotProfile
from armsight.validate import positive


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seconds", type=positive(), default=10.0, help="simulated seconds of the camera run")
    parser.add_argument("--seed", type=int, default=0, help="scene seed")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--threads", type=positive(int), default=None,
                        help="CPUs the run may use, llvmpipe's rasteriser threads among them (default: every CPU "
                             "this process may use; 1: one core, one rasteriser thread)")
    from armsight.bringup.world import add_profile_argument

    add_profile_argument(parser)


def available_cpus() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def limit_threads(threads: int | None) -> int:
    """Let the run use ``threads`` CPUs (None: all it may use now), llvmpipe as many rasteriser threads; the
    number used. Before any GL context exists: llvmpipe reads its thread count once."""
    cpus = available_cpus()
    n = cpus if threads is None else min(int(threads), cpus)
    os.environ["LP_NUM_THREADS"] = str(n)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"  # nothing here wants a BLAS pool beside the rasteriser
    if n < cpus and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, set(sorted(os.sched_getaffinity(0))[-n:]))
    return n


def _wave(cell, k: int) -> None:
    """The k-th move of a loop between the observation, home and a reach to the side."""
    prof = cell.profile
    poses = [prof.poses.observation, prof.poses.home, (650, 480, 260, 90, 400)]
    grip = [prof.gripper.open_pulse, prof.gripper.cube_closed_pulse, prof.gripper.open_pulse]
    p = poses[k % len(poses)]
    cell.bus.move(0.8, [*zip(prof.arm_servo_ids, p, strict=True), (prof.gripper.servo_id, grip[k % len(grip)])])


def run(seconds: float = 10.0, seed: int = 0, *, profile: RobotProfile, threads: int = 1) -> dict:
    """The figures; ``threads`` is what :func:`limit_threads` set up (reported, not applied here)."""
    import numpy as np

    from armsight.bringup.sim_world import open_workcell
    from armsight.sim.gl_backend import ensure_gl_backend
    from armsight.sim.scenario import ScenarioConfig

    backend = ensure_gl_backend()
    cell = open_workcell(ScenarioConfig(seed=seed, blocks=6, calibration_tag=True), profile)
    frame_rate = cell.wrist_camera.frame_rate
    try:
        cell.render_wrist()  # the first frame builds the GL context
        # Physics alone, with the arm ramping (the per-step path).
        steps = 0
        t0 = time.perf_counter()
        for k in range(6):
            _wave(cell, k)
            cell.advance(1.0)
            steps += int(round(1.0 / cell.model.opt.timestep))
        physics_steps_per_s = steps / (time.perf_counter() - t0)

        # Rendering alone.
        ms = []
        for _ in range(60):
            cell.advance(1.0 / frame_rate)
            t = time.perf_counter()
            cell.render_wrist()
            ms.append((time.perf_counter() - t) * 1000.0)

        # Both: the camera at 30 frames per simulated second while the arm keeps moving.
        frames = int(round(seconds * frame_rate))
        sim0 = cell.now()
        t0 = time.perf_counter()
        cpu0 = time.process_time()
        next_move = cell.now()
        k = 0
        for _ in range(frames):
            if cell.now() >= next_move:
                _wave(cell, k)
                k += 1
                next_move = cell.now() + 1.0
            cell.clock.sleep(1.0 / frame_rate)
            cell.wrist_camera.read()
        wall = time.perf_counter() - t0
        cpu = time.process_time() - cpu0
        sim = cell.now() - sim0
    finally:
        cell.close()
    return {
        "physics_steps_per_s": round(physics_steps_per_s, 1),
        "render_ms_median": round(float(np.median(ms)), 3),
        "realtime_factor_with_camera": round(sim / wall, 3),
        "realtime_factor_cpu_time": round(sim / cpu, 3) if cpu > 0 else None,
        "frames": frames,
        "sim_seconds": round(sim, 3),
        "gl_backend": backend,
        "threads": threads,
    }


def main(args: argparse.Namespace) -> int:
    threads = limit_threads(args.threads)
    result = run(args.seconds, args.seed, profile=args.profile, threads=threads)
    print_figures(result, args.json)
    return 0
