"""The real arm's calibration workflow, played through on one simulated arm: what the calibrate commands do, in
the order a person does them on a real JetArm, each step using the files of the steps before it.

1. ``intrinsics``: the chessboard held in front of the wrist camera (:data:`BOARD_VIEWS` rendered views) ->
   camera_info.yaml (plumb-bob with k3 held at 0, views that disagree left out);
2. ``servos``: the calibration tag at 30 poses -> servo_offsets.yaml (zero offsets of servos 1..4, servo 5's
   from the fitted mount's roll, applied by the bus from here on, and the camera mount fitted with them);
3. ``extrinsics``: the tag at the observation pose -> transform.yaml (the camera there from the calibrated
   kinematics, link lengths and mount, where the arm stands on average when told that pose, checked against
   the tag's corners: ``calibrate extrinsics --camera-pose kinematics --hand-eye servo_offsets.yaml``);
4. ``offsets``: blocks at known points (the simulator's truth) -> calibration.yaml's pixel correction, measured
   with the apps' own detector and mapping, kept only when it helps on a layout it was not fitted on;
5. ``colors``: labelled renders of the level's rooms -> lab_config.yaml (``calibrate colors --scenes 40``).

Every step runs at the same realism level on the arm and camera of ``arm_seed`` (its scenes differ: the tag
scene, the chessboard, the block layouts), as the apps' run then does (``run --realism LEVEL --seed N
--config-dir DIR``). :func:`run_workflow` returns each stage with the files it leaves (cumulative), so a caller
can score the arm after every stage.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from armsight.robot.profile import RobotProfile

STAGES = ("uncalibrated", "intrinsics", "servos", "extrinsics", "offsets", "colors")
BOARD_VIEWS = 20
OFFSET_LAYOUTS = 4
OFFSET_BLOCKS = 8
OFFSET_SEED_STEP = 1000  # the offsets stage's layouts: arm_seed + OFFSET_SEED_STEP * (k + 1)
# The tag scene of the servos and extrinsics stages: arm_seed's arm in a scene of its own. Not arm_seed's own
# scene: a scene's seed also draws where each servo stops inside its deadband, and a calibration whose visit
# of the observation pose landed exactly where the scored scene's first visit lands (the same draws) would
# be scored on the one visit it knows, which no real calibration is.
TAG_SEED_STEP = 500

# The file each stage leaves, by its --config-dir name.
STAGE_FILE = {"intrinsics": "camera_info.yaml", "servos": "servo_offsets.yaml", "extrinsics": "transform.yaml",
              "offsets": "calibration.yaml", "colors": "lab_config.yaml"}


@dataclass
class Stage:
    name: str
    files: dict[str, Path] = field(default_factory=dict)  # --config-dir name -> file, every stage so far
    summary: dict[str, Any] = field(default_factory=dict)

    def world_files(self) -> dict[str, str | Path | None]:
        """The WorldOptions fields these files set (the camera_info a run's frames carry, the servo deviations)."""
        cam = self.files.get("camera_info.yaml")
        return {"camera_info": str(cam) if cam is not None else None,
                "servo_offsets": self.files.get("servo_offsets.yaml")}


def _world(profile: RobotProfile, scenario: Any, files: dict[str, Path]):
    from armsight.bringup.world import WorldOptions, open_world

    return open_world(WorldOptions(profile=profile, robot="sim", scenario=scenario,
                                   **Stage("", files).world_files()))


def stage_intrinsics(profile: RobotProfile, level: str, arm_seed: int, out: Path) -> dict[str, Any]:
    from armsight.calibration.chessboard import Board, render_sim_views
    from armsight.calibration.intrinsics import calibrate_intrinsics, intrinsics_error
    from armsight.config.camera_info_file import write_camera_info_file

    board = Board()
    views, truth = render_sim_views(board, BOARD_VIEWS, arm_seed, profile=profile, realism=level)
    res = calibrate_intrinsics([(name, img) for name, img, _ in views], board, fix_k3=True)
    write_camera_info_file(out, res.camera, header=f"armsight calibration workflow: intrinsics, {level} arm "
                                                   f"{arm_seed}; RMS {res.rms_px:.4f} px")
    return {"rms_px": round(res.rms_px, 4), "views_used": len(res.used), "views_rejected": len(res.rejected),
            "sim_truth": intrinsics_error(res.camera, truth)}


def stage_servos(profile: RobotProfile, level: str, arm_seed: int, files: dict[str, Path], out: Path
                 ) -> dict[str, Any]:
    from armsight.calibration.extrinsics import nominal_T_world_tag, sim_tag_height, tag_scene
    from armsight.calibration.servos import run_servo_calibration, servo_poses
    from armsight.config.camera_info_file import load_camera_info
    from armsight.config.servo_offsets_file import write_servo_offsets

    # The poses are chosen with the shipped camera (60 px clear of the edges), the same list for every arm.
    poses = servo_poses(profile, load_camera_info())
    world = _world(profile, tag_scene(arm_seed + TAG_SEED_STEP, level, arm_seed=arm_seed), files)
    try:
        fit, used = run_servo_calibration(world, nominal_T_world_tag(sim_tag_height(world)), poses=poses)
        drawn = dict(world.sim.errors.robot.servo_offsets)
    finally:
        world.close()
    write_servo_offsets(out, fit.deviations, extra={
        "estimate": {int(k): round(v, 3) for k, v in fit.offsets.items()}, "unobservable": fit.unobservable,
        "hand2cam_tf_matrix": fit.T_tool_cam, "poses": used,
        "link_deltas_m": {k: round(v, 7) for k, v in fit.link_deltas_m.items()}})
    fitted = [s for s in fit.offsets if s not in fit.unobservable]
    err = [abs(fit.offsets[s] - drawn.get(s, 0)) for s in fitted]
    e5 = round(abs(fit.offsets[5] - drawn.get(5, 0)), 3)
    return {"residual_px": round(fit.residual_px, 4), "residual_before_px": round(fit.residual_before_px, 4),
            "views": fit.views, "sim_truth": {"median_abs_error_pulses": round(float(np.median(err)), 3),
                                              "servo5_abs_error_pulses": e5,
                                              "abs_error_pulses": {str(s): round(e, 3) for s, e in
                                                                   zip(fitted, err, strict=True)}}}


def stage_extrinsics(profile: RobotProfile, level: str, arm_seed: int, files: dict[str, Path], out: Path
                     ) -> dict[str, Any]:
    from armsight.calibration.extrinsics import nominal_T_world_tag, run_extrinsics, sim_tag_height, tag_scene
    from armsight.calibration.servos import calibrated_kinematics
    from armsight.config.transform_file import read_hand_camera, write_transform
    from armsight.geometry.transforms import rotation_angle_deg

    servo_file = files.get("servo_offsets.yaml")
    mount = read_hand_camera(servo_file) if servo_file is not None else None
    kin = calibrated_kinematics(servo_file, profile) if servo_file is not None else None
    world = _world(profile, tag_scene(arm_seed + TAG_SEED_STEP, level, arm_seed=arm_seed), files)
    try:
        res = run_extrinsics(world, T_tool_cam=mount, T_world_tag=nominal_T_world_tag(sim_tag_height(world)),
                             camera_pose="kinematics" if mount is not None else "tag", kinematics=kin)
        T_true = world.sim.T_world_cam()
    finally:
        world.close()
    write_transform(out, res.transform, header=f"armsight calibration workflow: extrinsics, {level} arm {arm_seed}")
    T = res.transform.T_world_cam
    return {"reprojection_px": round(res.reprojection_px, 4),
            "sim_truth": {"camera_position_err_mm": round(float(np.linalg.norm(T[:3, 3] - T_true[:3, 3])) * 1000, 3),
                          "camera_rotation_err_deg": round(rotation_angle_deg(T[:3, :3], T_true[:3, :3]), 4)}}


def stage_offsets(profile: RobotProfile, level: str, arm_seed: int, files: dict[str, Path], out: Path
                  ) -> dict[str, Any]:
    """Blocks at known points in :data:`OFFSET_LAYOUTS` layouts (each a fresh visit of the observation pose),
    matched to the truth by label; the per-axis offset (no scale: :mod:`armsight.calibration.offsets`) is
    written only when, fitted on all layouts but one, it brings the one left out closer
    (:func:`armsight.calibration.offsets.heldout_check`); else calibration.yaml keeps the identity."""
    from armsight.calibration.offsets import fit_axis_correction, heldout_check, match_nearest
    from armsight.config.calibration_file import read_calibration, write_calibration
    from armsight.errors import ConfigError
    from armsight.geometry.axis_correction import AxisCorrection
    from armsight.sim.scenario import ScenarioConfig

    layouts: list[tuple[np.ndarray, np.ndarray]] = []
    k = 0
    while len(layouts) < OFFSET_LAYOUTS and k < 4 * OFFSET_LAYOUTS:
        k += 1
        scenario = ScenarioConfig(seed=arm_seed + OFFSET_SEED_STEP * k, blocks=OFFSET_BLOCKS, overview_camera=False,
                                  realism=level, arm_seed=arm_seed)
        try:
            found, truth = observe_blocks(profile, scenario, files, correct=False)
        except ConfigError:  # a layout that does not fit the work area
            continue
        measured, known = [], []
        for label in {b.label for b in truth}:
            m = np.array([p for lab, p in found if lab == label]).reshape(-1, 3)
            t = np.array([b.position for b in truth if b.label == label]).reshape(-1, 3)
            for i, j in match_nearest(m, t):
                measured.append(m[i])
                known.append(t[j])
        layouts.append((np.array(measured).reshape(-1, 3), np.array(known).reshape(-1, 3)))
    all_m = np.concatenate([m for m, _ in layouts])
    all_k = np.concatenate([t for _, t in layouts])
    fit = fit_axis_correction(all_m, all_k, fit_scale=False)
    check = heldout_check(layouts, fit_scale=False)
    applied = check is not None and check.helps
    cal = read_calibration(None)
    cal.pixel = fit.correction if applied else AxisCorrection()
    verdict = (f"held out: {check.before_mm:.3f} mm without, {check.after_mm:.3f} mm with"
               if check is not None else "no held-out check") + ("" if applied else "; not applied")
    write_calibration(out, cal, header=f"armsight calibration workflow: offsets, {level} arm {arm_seed}; "
                                       f"{fit.pairs} blocks, RMS {fit.rms_before_mm:.3f} -> {fit.rms_after_mm:.3f} mm; "
                                       f"{verdict}")
    return {"blocks": fit.pairs, "rms_before_mm": round(fit.rms_before_mm, 4),
            "rms_after_mm": round(fit.rms_after_mm, 4), "applied": applied,
            **(check.as_dict() if check is not None else {})}


def observe_blocks(profile: RobotProfile, scenario: Any, files: dict[str, Path], correct: bool = True
                   ) -> tuple[list[tuple[str, np.ndarray]], list[Any]]:
    """At the observation pose of ``scenario``, with these files (as ``run --config-dir`` reads them): every
    block the apps' detector finds as (label, world position of its centre), and the true blocks."""
    from armsight.apps.table_view import TableView, read_table_config
    from armsight.calibration.extrinsics import grab_frames, move_and_settle

    cfg = read_table_config(files.get("lab_config.yaml"), files.get("transform.yaml"),
                            files.get("calibration.yaml") if correct else None)
    world = _world(profile, scenario, files)
    try:
        move_and_settle(world, profile.poses.observation, gripper=profile.gripper.open_pulse)
        image = grab_frames(world, 1)[0]
        truth = list(world.sim.ground_truth().blocks)
        camera = world.camera_info
    finally:
        world.close()
    view = TableView(cfg, camera, None, profile)
    return [(o.label, np.asarray(o.position, dtype=float)) for o in view.detect(image)], truth


COLOR_SCENES = 40


def learn_colors(profile: RobotProfile, level: str, out: Path, scenes: int = COLOR_SCENES) -> dict[str, Any]:
    """``calibrate colors --realism LEVEL --scenes 40``: thresholds from labelled renders of the level's rooms.
    Forty rooms, not the command's sixteen: a block's shade is drawn per block, and the rarer shades (a light,
    purple-tinted blue under a bright lamp) fall outside a box learnt from fewer."""
    from armsight.calibration.colors import learn_thresholds, simulated_frames
    from armsight.config.lab_config import load_lab_config, save_lab_config

    frames = simulated_frames(profile, level, scenes=scenes)
    cal = learn_thresholds(frames, ["red", "green", "blue"], load_lab_config(None))
    save_lab_config(cal.config, out)
    return {"scenes": scenes, "colours": {c.name: {"margin_to_nearest_colour": c.margin_to_nearest_colour,
                                                   "margin_to_table": c.margin_to_table} for c in cal.colours}}


def run_workflow(profile: RobotProfile, level: str, arm_seed: int, out_dir: Path,
                 colors: Path | None = None) -> list[Stage]:
    """Every stage on ``arm_seed``'s arm, writing into ``out_dir`` (a --config-dir once done). ``colors``: a
    lab_config.yaml learnt already for this level (the colours do not depend on the arm), copied in; else
    learnt here."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stages = [Stage("uncalibrated")]
    files: dict[str, Path] = {}

    def done(name: str, summary: dict[str, Any]) -> None:
        files[STAGE_FILE[name]] = out_dir / STAGE_FILE[name]
        stages.append(Stage(name, dict(files), summary))

    done("intrinsics", stage_intrinsics(profile, level, arm_seed, out_dir / STAGE_FILE["intrinsics"]))
    done("servos", stage_servos(profile, level, arm_seed, files, out_dir / STAGE_FILE["servos"]))
    done("extrinsics", stage_extrinsics(profile, level, arm_seed, files, out_dir / STAGE_FILE["extrinsics"]))
    done("offsets", stage_offsets(profile, level, arm_seed, files, out_dir / STAGE_FILE["offsets"]))
    lab = out_dir / STAGE_FILE["colors"]
    if colors is not None:
        shutil.copyfile(colors, lab)
        done("colors", {"from": str(colors)})
    else:
        done("colors", learn_colors(profile, level, lab))
    return stages
