"""Seeded layouts and the run options (variations, noise): same seed, same scene, every time."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armsight.config.catalogue import default_catalogue
from armsight.errors import ConfigError
from armsight.geometry.work_area import WORK_AREA_CENTRE, WORK_AREA_SIZE
from armsight.robot.profile_registry import get_profile
from armsight.sim.scenario import (
    ScenarioConfig,
    _separated,
    _square,
    layout_blocks,
)
from armsight.sim.workcell import Workcell

JETARM = get_profile("jetarm")
CAT = default_catalogue()
BLOCK_SIZE = CAT.block_size
LABELS = CAT.labels


def _polys(placements):
    return [_square(p.position[0], p.position[1], np.radians(p.yaw_deg), BLOCK_SIZE / 2) for p in placements]


@pytest.mark.parametrize(("seed", "blocks", "pairs"), [(s, 8, 0) for s in range(6)] + [(0, 12, 2), (1, 12, 0)])
def test_layout_is_inside_the_work_area_and_without_overlap(seed, blocks, pairs):
    placements = layout_blocks(ScenarioConfig(seed=seed, blocks=blocks, touching_pairs=pairs))
    assert len(placements) == blocks
    polys = _polys(placements)
    cx, cy, _ = WORK_AREA_CENTRE
    for poly in polys:
        assert np.all(np.abs(poly[:, 0] - cx) < WORK_AREA_SIZE[0] / 2)
        assert np.all(np.abs(poly[:, 1] - cy) < WORK_AREA_SIZE[1] / 2)
    touching = {(2 * k, 2 * k + 1) for k in range(pairs)}
    for i in range(len(polys)):
        for j in range(i + 1, len(polys)):
            assert _separated(polys[i], polys[j], 0.0001 if (i, j) in touching else 0.002)


def test_six_blocks_hold_every_label_once():
    assert sorted(p.label for p in layout_blocks(ScenarioConfig(seed=5, blocks=6))) == sorted(LABELS)


@pytest.mark.parametrize(("seed", "blocks"), [(s, 6) for s in range(4)] + [(0, 11)])
def test_touching_pairs_are_same_label_face_to_face(seed, blocks):
    placements = layout_blocks(ScenarioConfig(seed=seed, blocks=blocks, touching_pairs=2))
    for a, b in ((placements[0], placements[1]), (placements[2], placements[3])):
        assert a.label == b.label
        d = np.subtract(b.position, a.position)[:2]
        assert np.linalg.norm(d) == pytest.approx(BLOCK_SIZE, abs=0.001)
        # Face to face: the offset runs along one of the block's own axes.
        ang = (np.degrees(np.arctan2(d[1], d[0])) - a.yaw_deg) % 90.0
        assert min(ang, 90.0 - ang) < 0.01
        assert (a.yaw_deg - b.yaw_deg) % 90.0 == pytest.approx(0.0, abs=1e-6) or \
            (a.yaw_deg - b.yaw_deg) % 90.0 == pytest.approx(90.0, abs=1e-6)


def test_touching_pairs_from_given_labels():
    placements = layout_blocks(ScenarioConfig(seed=1, labels=["red", "blue", "red", "tag1"], touching_pairs=1))
    reds = [p for p in placements if p.label == "red"]
    assert np.linalg.norm(np.subtract(reds[0].position, reds[1].position)) == pytest.approx(BLOCK_SIZE, abs=0.001)
    with pytest.raises(ConfigError):
        layout_blocks(ScenarioConfig(seed=1, labels=["red", "blue"], touching_pairs=1))


def test_bad_scenarios_name_the_key():
    with pytest.raises(ConfigError, match="labels"):
        ScenarioConfig(labels=["purple"]).validate()
    with pytest.raises(ConfigError, match="moving_target"):
        ScenarioConfig(moving_target="cat").validate()


def _everything(seed: int) -> ScenarioConfig:
    return ScenarioConfig(seed=seed, blocks=5, touching_pairs=1, light_variation=True, shade_variation=True,
                          sensor_noise=True, overview_camera=False)


def test_same_seed_same_scene_and_same_images():
    a, b, c = (Workcell(_everything(s), JETARM) for s in (11, 11, 12))
    try:
        for w in (a, b, c):
            w.bus.move(0.5, [(1, 540)])
            w.clock.sleep(0.3)
        ga, gb = a.ground_truth(), b.ground_truth()
        for x, y in zip(ga.blocks, gb.blocks, strict=True):
            assert (x.name, x.label, x.yaw_deg) == (y.name, y.label, y.yaw_deg)
            assert np.array_equal(x.position, y.position)
        assert np.array_equal(ga.T_world_cam, gb.T_world_cam)
        for _ in range(2):  # the noise sequence repeats too
            assert np.array_equal(a.render_wrist(), b.render_wrist())
        assert not np.array_equal(a.render_wrist(), c.render_wrist())
    finally:
        for w in (a, b, c):
            w.close()


def test_sensor_noise_is_a_few_grey_levels():
    clean = Workcell(ScenarioConfig(seed=4, blocks=3, overview_camera=False), profile=JETARM)
    noisy = Workcell(ScenarioConfig(seed=4, blocks=3, sensor_noise=True, overview_camera=False), profile=JETARM)
    try:
        diff = noisy.render_wrist().astype(float) - clean.render_wrist().astype(float)
        assert 1.5 < diff.std() < 4.0 and abs(diff.mean()) < 0.5
    finally:
        clean.close()
        noisy.close()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_varied_light_and_shades_stay_inside_the_thresholds(seed):
    w = Workcell(ScenarioConfig(seed=seed, labels=["red", "green", "blue"] * 2, light_variation=True,
                                shade_variation=True, overview_camera=False), profile=JETARM)
    try:
        gt = w.ground_truth()
        lab = cv2.cvtColor(w.render_wrist(), cv2.COLOR_BGR2LAB)
        T_cam_world = np.linalg.inv(gt.T_world_cam)
        for b in gt.blocks:
            p = T_cam_world[:3, :3] @ (b.position + [0, 0, b.size / 2]) + T_cam_world[:3, 3]
            u, v = np.round((gt.K @ (p / p[2]))[:2]).astype(int)
            patch = lab[v - 3:v + 4, u - 3:u + 4].reshape(-1, 3)
            r = CAT.lab_range(b.label)  # the vendor's default thresholds
            lo, hi = r.lower, r.upper
            assert np.all(patch >= lo) and np.all(patch <= hi), (b.label, patch.min(0), patch.max(0))
    finally:
        w.close()
