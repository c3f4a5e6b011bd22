"""IK pitch-search speed against ikpy, round-trip error.

Targets: random joint angles inside the limits (fixed seed), kept when their tool point is above the table
and their pitch lies in the search's range [-90, 90] (so that each target is reachable by the search being
timed); the target is that tool point. A second set drops the pitch rule (any in-limit pose above the table)
and only counts what each solver solves: ikpy (position only) can then reach targets that need a pitch
outside [-90, 90]; those are checked again with our search over the whole circle [-180, 180].

Ours: :func:`set_pose_target` (the entry point the apps call) with the full pitch search (requested pitch 80, the
apps' pick pitch, range [-90, 90] at 1 degree) from the home pose. ikpy: a 5-DOF chain built in code
from the same link lengths and limits, position only, started from the home pose, on the same targets.
Each is timed as the median of ``--repeat`` runs per target, and the two alternately, target by target, so that
both see the same machine load; the figures are the medians over the targets.

Goals (issue 16, measured in one run): ``meets_speedup`` is ``speedup_vs_ikpy >= 500`` (REQUIRED_SPEEDUP) and
``meets_us_per_search`` is ``us_per_search_median <= 20`` (REQUIRED_US_PER_SEARCH); both figures come from the same
run, so the two keys say whether that one run met both goals.

Round trip: forward kinematics of our answer against the target; on the unrounded solution
(``roundtrip_max_err_mm``) and on the integer pulses the bus receives (``..._int_pulses``: the floor/ceil
choice closest to the target; ``..._plain_rounding``: nearest integers). Those are bounded by the 0.24 degree
pulse step, not by the IK.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from armsight.figures import print_figures
from armsight.robot.kinematics import fk_position_pitch
from armsight.robot.pose_target import round_pulses, set_pose_target
from armsight.robot.profile import RobotProfile

REQUESTED_PITCH = 80.0
PITCH_RANGE = (-90.0, 90.0)
RESOLUTION = 1.0
IKPY_SOLVED_MM = 1.0  # generous to ikpy: "solved" within 1 mm
REQUIRED_SPEEDUP = 500.0  # issue 16: speedup_vs_ikpy >= 500
REQUIRED_US_PER_SEARCH = 20.0  # issue 16: us_per_search_median <= 20
REQUIRED_ROUNDTRIP_MM = 0.1


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    parser.add_argument("--targets", type=int, default=1000, help="number of random reachable targets")
    parser.add_argument("--seed", type=int, default=0)
    from armsight.bringup.world import add_profile_argument

    add_profile_argument(parser)
    parser.add_argument("--repeat", type=int, default=5,
                        help="timed runs per target of our search and of ikpy's (the median of each)")
    parser.add_argument("--no-ikpy", action="store_true", help="skip the ikpy comparison")
    parser.add_argument("--no-any-pitch-set", action="store_true",
                        help="skip the second target set (any pitch; solved counts only)")


def random_targets(n: int, seed: int = 0, *, profile: RobotProfile,
                   pitch_range: tuple[float, float] | None = PITCH_RANGE) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) tool points above the table from random in-limit joint angles, and those angles (n, 5); with
    ``pitch_range``, only poses whose pitch lies inside it."""
    rng = np.random.default_rng(seed)
    lo = np.array([j.lower_deg for j in profile.joints])
    hi = np.array([j.upper_deg for j in profile.joints])
    points, angles = [], []
    while sum(len(p) for p in points) < n:
        a = rng.uniform(lo, hi, size=(max(n, 64), len(lo)))
        pos, pitch = fk_position_pitch(a, profile)
        keep = pos[:, 2] > 0.0
        if pitch_range is not None:
            keep &= (pitch >= pitch_range[0]) & (pitch <= pitch_range[1])
        points.append(pos[keep])
        angles.append(a[keep])
    return np.concatenate(points)[:n], np.concatenate(angles)[:n]


def ikpy_chain(profile: RobotProfile):
    """The JetArm as an ikpy chain, built from the profile's links and limits (no URDF).

    Base yaw about z; shoulder, elbow and wrist pitch about y (a positive turn about y tips the link down,
    so the ikpy joint value equals our t2, t3, t4 in radians); the tool hangs along the wrist's -z, which
    puts it 90 degrees below the forearm at zero wrist angle, as in our FK; the roll turns about it.
    """
    from ikpy.chain import Chain
    from ikpy.link import OriginLink, URDFLink

    L = profile.links
    j = profile.joints

    def bounds(k: int) -> tuple[float, float]:
        return float(np.radians(j[k].lower_deg)), float(np.radians(j[k].upper_deg))

    links = [
        OriginLink(),
        URDFLink("j1", [0, 0, 0], [0, 0, 0], rotation=[0, 0, 1], bounds=bounds(0)),
        URDFLink("j2", [0, 0, L.base_height], [0, 0, 0], rotation=[0, 1, 0], bounds=bounds(1)),
        URDFLink("j3", [L.link1, 0, 0], [0, 0, 0], rotation=[0, 1, 0], bounds=bounds(2)),
        URDFLink("j4", [L.link2, 0, 0], [0, 0, 0], rotation=[0, 1, 0], bounds=bounds(3)),
        URDFLink("j5", [0, 0, 0], [0, 0, 0], rotation=[0, 0, -1], bounds=bounds(4)),
        URDFLink("tool", [0, 0, -L.tool_length], [0, 0, 0], joint_type="fixed"),
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Chain(links, active_links_mask=[False, True, True, True, True, True, False])


def _ikpy_errors_mm(chain, targets: np.ndarray, init: np.ndarray, repeat: int = 1) -> tuple[np.ndarray, list[float]]:
    """ikpy's error (mm) on each target and its time (us) per target: the median of ``repeat`` runs, as ours."""
    errs, times = np.full(len(targets), np.inf), []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for i, target in enumerate(targets):
            runs = []
            for _ in range(max(1, repeat)):
                t0 = time.perf_counter_ns()
                q = chain.inverse_kinematics(target, initial_position=init)
                runs.append(time.perf_counter_ns() - t0)
            times.append(float(np.median(runs)) / 1e3)
            errs[i] = float(np.linalg.norm(chain.forward_kinematics(q)[:3, 3] - target)) * 1e3
    return errs, times


def any_pitch_comparison(n_targets: int, seed: int, profile: RobotProfile) -> dict:
    """Solved counts on targets from any in-limit pose above the table (no pitch rule)."""
    targets, _ = random_targets(n_targets, seed + 1, profile=profile, pitch_range=None)
    current = list(profile.poses.home)
    init = np.r_[0.0, np.radians(profile.angles_deg(current)), 0.0]
    ours = np.array([set_pose_target(t.tolist(), REQUESTED_PITCH, PITCH_RANGE, RESOLUTION, current,
                                     profile=profile).reachable for t in targets])
    circle = np.array([set_pose_target(t.tolist(), REQUESTED_PITCH, (-180.0, 180.0), RESOLUTION, current,
                                       profile=profile).reachable for t in targets])
    errs, _ = _ikpy_errors_mm(ikpy_chain(profile), targets, init)
    ikpy_ok = errs <= IKPY_SOLVED_MM
    return {
        "targets": int(len(targets)),
        "rule": "in-limit joint angles, tool point above the table, any pitch",
        "ours_solved_pitch_range_90": int(ours.sum()),
        "ours_solved_pitch_range_180": int(circle.sum()),
        "ikpy_solved": int(ikpy_ok.sum()),
        "ikpy_solved_ours_not_range_90": int((ikpy_ok & ~ours).sum()),
        "ikpy_solved_ours_not_range_180": int((ikpy_ok & ~circle).sum()),
    }


def run(n_targets: int = 1000, seed: int = 0, repeat: int = 5, with_ikpy: bool = True,
        any_pitch_set: bool = True, *, profile: RobotProfile) -> dict:
    targets, _ = random_targets(n_targets, seed, profile=profile)
    current = list(profile.poses.home)
    chain = ikpy_chain(profile) if with_ikpy else None
    init = np.r_[0.0, np.radians(profile.angles_deg(current)), 0.0]

    ours_us, ikpy_us = [], []
    ours_ok = np.zeros(len(targets), dtype=bool)
    ikpy_err = np.full(len(targets), np.inf)
    err_exact, err_int, err_nearest, found_pitch = [], [], [], []
    for i, target in enumerate(targets):
        tgt = target.tolist()
        times = []
        for _ in range(max(1, repeat)):
            t0 = time.perf_counter_ns()
            res = set_pose_target(tgt, REQUESTED_PITCH, PITCH_RANGE, RESOLUTION, current, profile=profile)
            times.append(time.perf_counter_ns() - t0)
        ours_us.append(float(np.median(times)) / 1e3)
        if res.reachable:
            ours_ok[i] = True
            p_exact, _ = fk_position_pitch(np.array(res.angles_deg), profile)
            p_int, _ = fk_position_pitch(profile.angles_deg(res.pulses), profile)
            err_exact.append(float(np.linalg.norm(p_exact - target)) * 1e3)
            err_int.append(float(np.linalg.norm(p_int - target)) * 1e3)
            p_near, _ = fk_position_pitch(profile.angles_deg(round_pulses(np.array(res.pulses_exact), profile)),
                                          profile)
            err_nearest.append(float(np.linalg.norm(p_near - target)) * 1e3)
            found_pitch.append(res.pitch_deg)
        if chain is not None:
            e, t = _ikpy_errors_mm(chain, target[None, :], init, repeat)
            ikpy_err[i] = e[0]
            ikpy_us.extend(t)

    out: dict = {
        "targets": int(len(targets)),
        "us_per_search_median": round(float(np.median(ours_us)), 2),
        "ikpy_us_per_search_median": round(float(np.median(ikpy_us)), 2) if ikpy_us else None,
        "speedup_vs_ikpy": round(float(np.median(ikpy_us)) / float(np.median(ours_us)), 1) if ikpy_us else None,
        "roundtrip_max_err_mm": float(f"{max(err_exact):.3g}") if err_exact else None,
        "roundtrip_max_err_mm_int_pulses": round(max(err_int), 3) if err_int else None,
        "roundtrip_median_err_mm_int_pulses": round(float(np.median(err_int)), 3) if err_int else None,
        "roundtrip_max_err_mm_int_pulses_plain_rounding": round(max(err_nearest), 3) if err_nearest else None,
        "ours_solved": int(ours_ok.sum()),
        "requested_pitch_deg": REQUESTED_PITCH,
        "pitch_range_deg": list(PITCH_RANGE),
        "resolution_deg": RESOLUTION,
        "found_at_requested_pitch": int(sum(1 for p in found_pitch if p == REQUESTED_PITCH)),
        "us_per_search_p90": round(float(np.percentile(ours_us, 90)), 2),
        "repeats_per_target": max(1, repeat),
        "seed": seed,
        "target_rule": "in-limit joint angles, tool point above the table, pitch in [-90, 90]",
    }
    if chain is not None:
        ikpy_ok = ikpy_err <= IKPY_SOLVED_MM
        out.update({
            "ikpy_solved": int(ikpy_ok.sum()),
            "ikpy_solved_threshold_mm": IKPY_SOLVED_MM,
            "ikpy_solved_within_0.1mm": int((ikpy_err <= 0.1).sum()),
            "ikpy_solved_ours_not": int((ikpy_ok & ~ours_ok).sum()),
            "ours_solved_ikpy_not": int((ours_ok & ~ikpy_ok).sum()),
            "ours_solves_every_target_ikpy_solves": bool(not (ikpy_ok & ~ours_ok).any()),
            "ikpy_us_per_search_p90": round(float(np.percentile(ikpy_us, 90)), 2),
        })
        out.update(goals(out["us_per_search_median"], out["speedup_vs_ikpy"]))
    if chain is not None and any_pitch_set:
        out["any_pitch_set"] = any_pitch_comparison(n_targets, seed, profile)
    out["meets_roundtrip"] = bool(out["roundtrip_max_err_mm"] is not None
                                  and out["roundtrip_max_err_mm"] <= REQUIRED_ROUNDTRIP_MM)
    return out


def goals(us_per_search_median: float, speedup_vs_ikpy: float) -> dict:
    """The issue's goals against one run's figures, with the thresholds they are compared with."""
    return {"meets_speedup": bool(speedup_vs_ikpy >= REQUIRED_SPEEDUP), "required_speedup": REQUIRED_SPEEDUP,
            "meets_us_per_search": bool(us_per_search_median <= REQUIRED_US_PER_SEARCH),
            "required_us_per_search": REQUIRED_US_PER_SEARCH}


def main(args: argparse.Namespace) -> int:
    out = run(args.targets, args.seed, args.repeat, with_ikpy=not args.no_ikpy,
              any_pitch_set=not args.no_any_pitch_set, profile=args.profile)
    print_figures(out, args.json, width=40)
    return 0
