"""sorting detection speed and accuracy against ground truth

``armsight bench vision --json`` renders simulated wrist frames at the observation pose (fixed seeds; 3 to 9
blocks, colours and tags; light and shade variation and sensor noise on; a touching pair in every third
scene), keeps them in memory, then times the one-pass sorting detector (three colours, three tags, the
work-area region computed per frame), the course's own per-frame pipeline and a lean form of it (the
same steps without the course's repeated work; :mod:`armsight.bench.seed_pipeline`) on one core, and scores
the detector against the simulator's truth. ``speedup`` is over the course's pipeline, ``lean_speedup`` over
the lean one.

``--realism realistic|harsh`` renders the frames with that level's errors (armsight.sim.realism: the real
camera's intrinsics and lens, light level and colour, the moving shadow, real block shades, the textured table,
distractors) and scores against the true camera; the detector gets the shipped camera_info (``--camera fk``) or
the true camera (``--camera truth``), and the thresholds of ``--lab-config`` (default the vendor's).
``--arm-seed N --config-dir DIR`` renders every frame on arm N (its rooms still differ) and gives the detector
what the calibration workflow left for that arm in DIR (``--camera calibrated``: camera_info.yaml and
transform.yaml; lab_config.yaml unless ``--lab-config``; the arm at the observation pose through
servo_offsets.yaml's deviations), as ``run --config-dir DIR`` would.

Times: ``ms_per_frame_median``, ``seed_pipeline_ms_per_frame_median`` and
``lean_seed_pipeline_ms_per_frame_median`` are the CPU time of the detecting
thread (``time.thread_time``) with OpenCV held to one thread, so that other processes on a shared machine do
not inflate them; the wall-clock medians are reported beside them (``*_wall_median``).

Scoring: a detection matches a true block of the same label whose top-face centre, projected with the
true camera, lies within ``--match-px``; pairs are taken nearest first, one to one. Centre errors are in
pixels to that projected top-face centre. Yaw errors compare the detection's image yaw with the image angle
of the true top face's edge, modulo 90 degrees. ``touching_split_rate`` is the share of touching pairs of
colour blocks (same label, centres less than 1.1 block sizes apart) of which both blocks were matched.
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armsight.figures import print_figures
from armsight.robot.profile import RobotProfile
from armsight.validate import OUT_FILE, Number, positive

SCENE_SEED_BASE = 4000


@dataclass
class BenchFrame:
    image: np.ndarray
    K: np.ndarray
    D: np.ndarray
    T_world_cam: np.ndarray
    size: tuple[int, int]
    truth: list  # BlockTruth
    # What the detector is told about the camera (the shipped camera_info); None: the true K and D above.
    info_K: np.ndarray | None = None
    info_D: np.ndarray | None = None


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--frames", type=Number(int, lo=1), default=300, help="number of simulated frames (default 300)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    from armsight.bringup.world import add_profile_argument

    add_profile_argument(p)
    p.add_argument("--match-px", type=positive(), default=10.0, help="match gate in pixels (default 10)")
    p.add_argument("--annotate", type=OUT_FILE, default=None, help="write an annotated PNG of the first frame here")
    p.add_argument("--camera", choices=("truth", "fk", "calibrated"), default="fk",
                   help="camera given to the detector: forward kinematics of the commanded pulses with the shipped "
                        "camera_info (the apps' view, default), the simulator's true camera (pose, intrinsics, "
                        "lens: what a perfect calibration would give) or --config-dir's calibrated one")
    p.add_argument("--arm-seed", type=int, default=None,
                   help="with --realism: every frame on this seed's arm and camera (the calibrated arm)")
    p.add_argument("--config-dir", type=Path, default=None,
                   help="the calibration workflow's files for --arm-seed's arm (camera_info.yaml, transform.yaml, "
                        "servo_offsets.yaml, lab_config.yaml)")
    from armsight.sim.realism import add_realism_argument

    add_realism_argument(p)
    p.add_argument("--lab-config", default=None,
                   help="colour thresholds (lab_config.yaml, e.g. from `armsight calibrate colors`; default the "
                        "vendor's)")


def scene_config(i: int, realism: str = "nominal", arm_seed: int | None = None):
    from armsight.sim.scenario import ScenarioConfig

    rng = np.random.default_rng(SCENE_SEED_BASE + i)
    n = int(rng.integers(3, 10))
    pairs = 1 if (i % 3 == 0 and n >= 4) else 0
    return ScenarioConfig(seed=SCENE_SEED_BASE + i, blocks=n, touching_pairs=pairs, light_variation=True,
                          shade_variation=True, sensor_noise=True, overview_camera=False, realism=realism,
                          arm_seed=arm_seed)


def render_frames(n: int, profile: RobotProfile, realism: str = "nominal", arm_seed: int | None = None,
                  deviation: dict[int, int] | None = None) -> list[BenchFrame]:
    """``n`` frames at the observation pose (``deviation``: the servo deviations a calibrated board adds)."""
    from armsight.bringup.sim_world import open_workcell
    from armsight.errors import ConfigError

    frames = []
    i = 0
    while len(frames) < n:
        cfg = scene_config(i, realism, arm_seed)
        i += 1
        try:
            cell = open_workcell(cfg, profile)
        except ConfigError:  # a layout that does not fit: the next seed
            continue
        try:
            pose = [p + (deviation or {}).get(sid, 0) for sid, p in zip(profile.arm_servo_ids,
                                                                        profile.poses.observation, strict=True)]
            cell.set_pose(pose, gripper=profile.gripper.open_pulse)
            img = cell.render_wrist()
            gt = cell.ground_truth()
            info = cell.camera_info
            # The true camera (K and lens) projects the truth; the detector is given the nominal camera_info.
            D = np.asarray(gt.D if gt.D is not None else info.D, float)
            frames.append(BenchFrame(img, np.asarray(gt.K, float), D,
                                     np.asarray(gt.T_world_cam, float), (info.width, info.height), list(gt.blocks),
                                     info_K=np.asarray(info.K, float), info_D=np.asarray(info.D, float)))
        finally:
            cell.close()
    return frames


def _true_image_geometry(frame: BenchFrame) -> tuple[np.ndarray, np.ndarray]:
    """Projected top-face centres (N, 2) and top-face image yaws (N,) of the true blocks."""
    from armsight.geometry.table_mapping import world_to_pixel

    pts = []
    for b in frame.truth:
        c, s = np.cos(np.radians(b.yaw_deg)), np.sin(np.radians(b.yaw_deg))
        top = b.position + np.array([0.0, 0.0, b.size / 2])
        pts += [top, top + 0.5 * b.size * np.array([c, s, 0.0])]
    px = world_to_pixel(np.array(pts), _lens(frame), frame.T_world_cam).reshape(-1, 2, 2)
    d = px[:, 1] - px[:, 0]
    return px[:, 0], np.degrees(np.arctan2(d[:, 1], d[:, 0]))


def _fold90(a: np.ndarray | float) -> np.ndarray:
    return (np.asarray(a) + 45.0) % 90.0 - 45.0


def score(frames: list[BenchFrame], detections: list[list], match_px: float) -> dict:
    tp = fp = fn = 0
    cerr: list[float] = []
    yerr: list[float] = []
    pairs_total = pairs_split = 0
    for frame, dets in zip(frames, detections, strict=True):
        centers, yaws = _true_image_geometry(frame)
        labels = [b.label for b in frame.truth]
        cand = []
        for ti, lab in enumerate(labels):
            for di, d in enumerate(dets):
                if d.label == lab:
                    e = float(np.hypot(d.center[0] - centers[ti][0], d.center[1] - centers[ti][1]))
                    if e <= match_px:
                        cand.append((e, ti, di))
        cand.sort()
        t_used: dict[int, int] = {}
        d_used: set[int] = set()
        for e, ti, di in cand:
            if ti in t_used or di in d_used:
                continue
            t_used[ti] = di
            d_used.add(di)
            cerr.append(e)
            yerr.append(abs(float(_fold90(dets[di].yaw_deg - yaws[ti]))))
        tp += len(t_used)
        fn += len(labels) - len(t_used)
        fp += len(dets) - len(d_used)
        for i in range(len(labels)):
            for j in range(i + 1, len(labels)):
                bi, bj = frame.truth[i], frame.truth[j]
                if labels[i] == labels[j] and not labels[i].startswith("tag") and \
                        np.linalg.norm(bi.position[:2] - bj.position[:2]) < 1.1 * bi.size:
                    pairs_total += 1
                    pairs_split += int(i in t_used and j in t_used)
    return {
        "recall": tp / max(1, tp + fn),
        "precision": tp / max(1, tp + fp),
        "center_err_px_p95": float(np.percentile(cerr, 95)) if cerr else float("nan"),
        "yaw_err_deg_p95": float(np.percentile(yerr, 95)) if yerr else float("nan"),
        "touching_split_rate": pairs_split / pairs_total if pairs_total else float("nan"),
        "_counts": {"true_blocks": tp + fn, "detections": tp + fp, "touching_pairs": pairs_total},
    }


def _lens(frame: BenchFrame):
    from armsight.geometry.camera_model import CameraModel

    return CameraModel(K=frame.K, D=frame.D, width=frame.size[0], height=frame.size[1])


def _camera_for(frame: BenchFrame, which: str, profile: RobotProfile, calibrated=None):
    from armsight.geometry.camera_model import CameraModel
    from armsight.geometry.table_mapping import TableMapping
    from armsight.robot.kinematics import camera_pose_pulses

    if which == "truth":  # the true camera: pose, intrinsics and lens (a perfectly calibrated one)
        return TableMapping(_lens(frame), frame.T_world_cam)
    if which == "calibrated":
        return calibrated
    T = camera_pose_pulses(list(profile.poses.observation), profile)
    lens = _lens(frame) if frame.info_K is None else CameraModel(K=frame.info_K, D=frame.info_D, width=frame.size[0],
                                                                   height=frame.size[1])
    return TableMapping(lens, T)


def calibrated_setup(config_dir: Path, lab_config: str | None):
    """(mapping, lab_config path, deviation) from a calibration workflow's folder."""
    from armsight.config.camera_info_file import load_camera_info
    from armsight.config.servo_offsets_file import read_servo_offsets
    from armsight.config.transform_file import read_transform
    from armsight.errors import ConfigError
    from armsight.geometry.table_mapping import TableMapping

    d = Path(config_dir)
    for name in ("camera_info.yaml", "transform.yaml"):
        if not (d / name).is_file():
            raise ConfigError(f"--camera calibrated needs {name} there (from the calibrate commands)",
                              key="--config-dir", value=str(d))
    mapping = TableMapping.from_transform(load_camera_info(d / "camera_info.yaml"),
                                          read_transform(d / "transform.yaml"))
    lab = lab_config or (str(d / "lab_config.yaml") if (d / "lab_config.yaml").is_file() else None)
    deviation = read_servo_offsets(d / "servo_offsets.yaml") if (d / "servo_offsets.yaml").is_file() else None
    return mapping, lab, deviation


def run(n_frames: int = 300, match_px: float = 10.0, camera: str = "fk", annotate: str | None = None,
        frames: list[BenchFrame] | None = None, *, profile: RobotProfile, realism: str = "nominal",
        lab_config: str | None = None, arm_seed: int | None = None, config_dir: Path | None = None) -> dict:
    import cv2

    from armsight.bench.seed_pipeline import LeanSeedPipeline, SeedPipeline
    from armsight.config.lab_config import default_lab_config_path, load_lab_config
    from armsight.errors import ConfigError
    from armsight.vision.sorting_detector import SortingDetector

    cv2.setNumThreads(1)
    calibrated, deviation = None, None
    if camera == "calibrated":
        if config_dir is None or arm_seed is None:
            raise ConfigError("the calibrated camera is one arm's: give --arm-seed N and --config-dir DIR",
                              key="--camera", value=camera)
        calibrated, lab_config, deviation = calibrated_setup(config_dir, lab_config)
    frames = frames if frames is not None else render_frames(n_frames, profile, realism, arm_seed, deviation)
    lab = load_lab_config(lab_config)
    det = SortingDetector(lab)
    seed_K = frames[0].K if frames[0].info_K is None else frames[0].info_K
    seed = SeedPipeline(lab_config or default_lab_config_path(), seed_K)
    lean = LeanSeedPipeline(lab_config or default_lab_config_path(), seed_K)
    ours_ms, seed_ms, ours_wall, seed_wall, results = [], [], [], [], []
    for f in frames:  # warm-up: first calls allocate
        det.set_camera(_camera_for(f, camera, profile, calibrated))
        det.detect(f.image)
        seed.detect(f.image)
        lean.detect(f.image)
        break
    det.wait_for_tables()  # the LAB tables, built in the background from the first camera model on
    # Each pipeline runs over all frames in its own loop, as it would in an app (interleaving them would let
    # one evict the other's tables from the caches between frames).
    for f in frames:
        cam = _camera_for(f, camera, profile, calibrated)
        w0, c0 = time.perf_counter(), time.thread_time()
        det.set_camera(cam)  # the region and the top-face plane (a no-op while the pose is unchanged)
        dets = det.detect(f.image)
        ours_ms.append((time.thread_time() - c0) * 1e3)
        ours_wall.append((time.perf_counter() - w0) * 1e3)
        results.append(dets)
    for f in frames:
        w0, c0 = time.perf_counter(), time.thread_time()
        seed.detect(f.image)
        seed_ms.append((time.thread_time() - c0) * 1e3)
        seed_wall.append((time.perf_counter() - w0) * 1e3)
    seed.close()
    lean_ms = []
    for f in frames:
        c0 = time.thread_time()
        lean.detect(f.image)
        lean_ms.append((time.thread_time() - c0) * 1e3)
    lean.close()
    s = score(frames, results, match_px)
    med, seed_med, lean_med = statistics.median(ours_ms), statistics.median(seed_ms), statistics.median(lean_ms)
    out = {"frames": len(frames), "ms_per_frame_median": round(med, 3),
           "seed_pipeline_ms_per_frame_median": round(seed_med, 3), "speedup": round(seed_med / med, 2),
           "lean_seed_pipeline_ms_per_frame_median": round(lean_med, 3), "lean_speedup": round(lean_med / med, 2)}
    out.update({k: (round(v, 4) if isinstance(v, float) else v) for k, v in s.items() if not k.startswith("_")})
    out["ms_per_frame_wall_median"] = round(statistics.median(ours_wall), 3)
    out["seed_pipeline_ms_per_frame_wall_median"] = round(statistics.median(seed_wall), 3)
    out["_counts"] = s["_counts"]
    if realism != "nominal" or lab_config is not None:
        out["realism"] = realism
        out["lab_config"] = str(lab_config) if lab_config else "vendor defaults"
    if camera != "fk" or arm_seed is not None:
        out["camera"] = camera
        out["arm_seed"] = arm_seed
    if annotate:
        Path(annotate).parent.mkdir(parents=True, exist_ok=True)
        if not cv2.imwrite(str(annotate), annotate_frame(frames[0], results[0])):
            raise ConfigError("could not write the image (a .png name in a writable folder?)", key="--annotate",
                              value=str(annotate))
    return out


def annotate_frame(frame: BenchFrame, dets: list) -> np.ndarray:
    import cv2

    img = frame.image.copy()
    centers, _ = _true_image_geometry(frame)
    for c in centers:
        cv2.circle(img, (int(round(c[0])), int(round(c[1]))), 3, (0, 255, 255), -1)
    for d in dets:
        cv2.polylines(img, [np.round(d.corners).astype(np.int32)], True, (255, 0, 255), 1)
        p = (int(round(d.center[0])), int(round(d.center[1])))
        cv2.drawMarker(img, p, (255, 0, 255), cv2.MARKER_CROSS, 9)
        cv2.putText(img, d.label, (p[0] + 6, p[1] - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 0), 1)
    return img


def main(args: argparse.Namespace) -> int:
    res = run(args.frames, args.match_px, args.camera, args.annotate, profile=args.profile, realism=args.realism,
              lab_config=args.lab_config, arm_seed=args.arm_seed, config_dir=args.config_dir)
    counts = res.pop("_counts")
    print_figures(res, args.json, width=36)
    if not args.json:
        print(f"{'(true blocks / detections / touching pairs)':36s} {counts}")
    return 0
