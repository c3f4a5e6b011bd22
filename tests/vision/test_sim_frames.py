"""Vision on frames rendered by the simulated workcell (MuJoCo): tag pose, and the bench's scoring."""

import numpy as np
import pytest

from armsight.geometry.transforms import invert_T, transform_points
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")

pytest.importorskip("armsight.sim.workcell")  # chooses the headless GL backend before mujoco loads


@pytest.fixture(scope="module")
def tag_scene():
    from armsight.sim.scenario import ScenarioConfig
    from armsight.sim.workcell import Workcell

    cell = Workcell(ScenarioConfig(seed=11, labels=["tag1", "tag2", "tag3", "red"], overview_camera=False), JETARM)
    try:
        cell.set_pose([500, 520, 210, 50, 500], gripper=200)
        yield cell.render_wrist(), cell.ground_truth()
    finally:
        cell.close()


def test_rendered_tag_pose_distance_within_one_percent(tag_scene):
    from armsight.vision.apriltags import TagDetector

    img, gt = tag_scene
    dets = {d.id: d for d in TagDetector().detect(img, tag_size=0.025, K=gt.K)}
    for b in gt.blocks:
        if not b.label.startswith("tag"):
            continue
        d = dets[int(b.label[3:])]
        top = b.position + np.array([0.0, 0.0, b.size / 2])
        true = float(np.linalg.norm(transform_points(invert_T(gt.T_world_cam), top)))
        assert abs(d.distance - true) / true < 0.01


def test_bench_scoring_on_a_few_frames():
    from armsight.bench.vision import render_frames, run

    frames = render_frames(3, profile=JETARM)
    out = run(frames=frames, profile=JETARM)
    for key in ("frames", "ms_per_frame_median", "seed_pipeline_ms_per_frame_median", "speedup", "recall",
                "precision", "center_err_px_p95", "yaw_err_deg_p95", "touching_split_rate",
                "lean_seed_pipeline_ms_per_frame_median", "lean_speedup"):
        assert key in out
    assert out["frames"] == 3
    assert out["recall"] > 0.9 and out["precision"] > 0.9


def test_lean_seed_pipeline_finds_what_the_course_pipeline_finds():
    from armsight.bench.seed_pipeline import LeanSeedPipeline, SeedPipeline
    from armsight.bench.vision import render_frames
    from armsight.config.lab_config import default_lab_config_path

    frames = render_frames(3, profile=JETARM)
    course = SeedPipeline(default_lab_config_path(), frames[0].K)
    lean = LeanSeedPipeline(default_lab_config_path(), frames[0].K)
    try:
        for f in frames:
            a = sorted((d.label, round(d.center[0], 1), round(d.center[1], 1)) for d in course.detect(f.image))
            b = sorted((d.label, round(d.center[0], 1), round(d.center[1], 1)) for d in lean.detect(f.image))
            assert [x[0] for x in a] == [x[0] for x in b]
            assert any(lab.startswith("tag") for lab, _, _ in a)
    finally:
        course.close()
        lean.close()


def test_sorting_detector_on_bench_frames_gives_what_the_plain_steps_give():
    """Simulated frames with sensor noise, light and shade, touching pairs: the one-pass path agrees with the
    plain functions on every detection, frame after frame on one detector."""
    from armsight.bench.vision import _camera_for, render_frames
    from armsight.vision.sorting_detector import SortingDetector

    from .plain_path import assert_same_detections, plain_detections

    frames = render_frames(4, profile=JETARM)
    det = SortingDetector()
    for f in frames:
        det.set_camera(_camera_for(f, "fk", JETARM))
        dets = det.detect(f.image)
        assert any(d.is_tag for d in dets) or len(dets) >= 3
        assert_same_detections(dets, plain_detections(det, f.image))
