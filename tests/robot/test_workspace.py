import numpy as np

from armsight.config.catalogue import default_catalogue
from armsight.robot.collision import REASONS
from armsight.robot.pose_target import set_pose_target
from armsight.robot.profile_registry import get_profile
from armsight.robot.workspace import (
    AT_OTHER_PITCH,
    AT_REQUESTED_PITCH,
    UNREACHABLE_COLLISION,
    UNREACHABLE_JOINT_LIMIT,
    UNREACHABLE_OUT_OF_REACH,
    draw_workspace,
    is_pickable,
    search_outcome,
    workspace_map,
)

JETARM = get_profile("jetarm")
PLACE_POSITIONS = default_catalogue().place_positions


def test_pickable_points():
    assert is_pickable(0.1655, 0.009, 0.015, (-90, 90), profile=JETARM)
    assert not is_pickable(0.5, 0.0, 0.015, (-90, 90), profile=JETARM)
    assert not is_pickable(0.15, 0.0, -0.01, (-90, 90), profile=JETARM)
    for x, y, z in PLACE_POSITIONS.values():
        assert is_pickable(x, y, z, (-90, 90), profile=JETARM)


def test_pickable_agrees_with_the_pose_target_search():
    rng = np.random.default_rng(0)
    pts = rng.uniform([-0.45, -0.45, 0.0], [0.45, 0.45, 0.1], size=(300, 3))
    found, cls = search_outcome(pts, 80.0, (-90, 90), 1.0, profile=JETARM)
    for p, f, c in zip(pts, found, cls, strict=True):
        res = set_pose_target(p, 80.0, (-90, 90), 1.0, JETARM.poses.home, profile=JETARM)
        assert res.reachable == (not np.isnan(f))
        if res.reachable:
            assert res.pitch_deg == f and c == (AT_REQUESTED_PITCH if f == 80.0 else AT_OTHER_PITCH)
        else:
            expected = {"out of reach": UNREACHABLE_OUT_OF_REACH, "joint limit": UNREACHABLE_JOINT_LIMIT,
                        **dict.fromkeys(REASONS.values(), UNREACHABLE_COLLISION)}
            assert c == expected[res.reason]


def test_radial_map_matches_the_direct_search():
    m = workspace_map(m_per_px=0.01, profile=JETARM)
    rng = np.random.default_rng(1)
    rows = rng.integers(0, m.classes.shape[0], 200)
    cols = rng.integers(0, m.classes.shape[1], 200)
    x, y = m.world(rows, cols)
    pts = np.stack([x, y, np.full_like(x, m.z)], axis=-1)
    _, cls = search_outcome(pts, m.pitch, m.pitch_range, m.resolution, profile=JETARM)
    # the map samples the radial line 4x finer than its pixels: allow a pixel's disagreement at region edges
    assert (cls == m.classes[rows, cols]).mean() > 0.97


def test_drawing_has_the_map_the_legend_and_a_summary():
    m = workspace_map(m_per_px=0.005, profile=JETARM)
    img, summary = draw_workspace(m, JETARM, default_catalogue())
    assert img.dtype == np.uint8 and img.shape[0] >= m.classes.shape[0] and img.shape[1] > m.classes.shape[1]
    assert summary["work_area_pickable_fraction"] > 0.95
    assert set(summary["place_positions_pickable"]) == set(PLACE_POSITIONS)
