import numpy as np
import pytest

from armsight.bench.ik import PITCH_RANGE, REQUESTED_PITCH, RESOLUTION, random_targets
from armsight.robot import pose_target
from armsight.robot.collision import NONE, collision_codes, surely_clear
from armsight.robot.pitch_search import (
    arc_step_by_turns,
    first_clear_pitch,
    nearest_arc_step,
    search_grid,
    search_pitches,
)
from armsight.robot.profile_registry import get_profile


@pytest.fixture(scope="module", params=["jetarm", "jetarm_rail"])
def profile(request):
    return get_profile(request.param)


def _answers(profile, targets, pitch_range, closed_form=True):
    cur = list(profile.poses.home)
    return [pose_target.set_pose_target(t.tolist(), REQUESTED_PITCH, pitch_range, RESOLUTION, cur, profile=profile,
                                        closed_form=closed_form) for t in targets]


@pytest.mark.parametrize("pitch_range", [PITCH_RANGE, (-180.0, 180.0)])
def test_the_closed_form_gives_the_batch_searchs_answers_on_the_bench_targets(profile, pitch_range):
    targets = np.concatenate([random_targets(1000, 0, profile=profile)[0],
                              random_targets(300, 1, profile=profile, pitch_range=None)[0]])
    fast = _answers(profile, targets, pitch_range)
    batch = _answers(profile, targets, pitch_range, closed_form=False)  # the batch search alone
    assert sum(r.reachable for r in batch) > 1000
    for f, b in zip(fast, batch, strict=True):
        assert f == b  # every field, the unrounded angles included, bit for bit


def test_the_closed_form_answers_most_bench_targets_itself(profile):
    targets, _ = random_targets(1000, 0, profile=profile)
    grid = search_grid(REQUESTED_PITCH, PITCH_RANGE, RESOLUTION)
    hits = sum(first_clear_pitch(tuple(t.tolist()), 0.0, grid, profile, 0.0) is not None for t in targets)
    assert hits >= 850


@pytest.mark.parametrize("pitch, rng, res", [(80, (-90, 90), 1), (100, (-90, 90), 1), (-95, (-90, 90), 2.5),
                                             (80, (70, 85), 1), (0, (-180, 180), 0.7)])
def test_the_grid_steps_name_the_search_pitches(pitch, rng, res):
    grid = search_grid(pitch, rng, res)
    assert np.array_equal(grid.pitches, search_pitches(pitch, rng, res))
    for m, i in grid.index.items():
        assert grid.pitches[i] == pytest.approx(pitch + m * res, abs=1e-9)
    assert sorted(grid.index) == list(range(grid.m_min, grid.m_max + 1))


def test_surely_clear_never_clears_a_colliding_pose(profile):
    rng = np.random.default_rng(7)
    lo = np.array([j.lower_deg for j in profile.joints]) - 0.2
    hi = np.array([j.upper_deg for j in profile.joints]) + 0.2
    poses = rng.uniform(lo, hi, size=(30000, 5))
    codes = collision_codes(poses, profile)
    clear = np.array([surely_clear(p, profile) for p in poses])
    assert not (clear & (codes != NONE)).any()
    assert clear.sum() > 0.9 * (codes == NONE).sum()  # and it is not just "no" (most clear poses pass)
    # near the table: the same poses with the table raised under them
    for table_z in (0.01, 0.03):
        codes = collision_codes(poses[:5000], profile, table_z)
        clear = np.array([surely_clear(p, profile, table_z) for p in poses[:5000]])
        assert not (clear & (codes != NONE)).any()


@pytest.mark.parametrize("roll, table_z", [(0.0, 0.0), (37.0, 0.0), (-90.0, 0.02), (110.0, 0.01)])
def test_the_closed_form_gives_the_batch_searchs_answers_near_the_table_and_the_base(profile, roll, table_z):
    # where the collision tests decide: tool points just above the (raised) table, next to the base and over it
    rng = np.random.default_rng(3)
    n = 400
    r, yaw = rng.uniform(0.0, 0.32, n), rng.uniform(-np.pi, np.pi, n)
    targets = np.c_[r * np.cos(yaw), r * np.sin(yaw), table_z + rng.uniform(-0.002, 0.04, n)]
    cur = list(profile.poses.home)

    def answers(closed_form=True):
        return [pose_target.set_pose_target(t.tolist(), REQUESTED_PITCH, PITCH_RANGE, RESOLUTION, cur, roll,
                                            profile=profile, table_z=table_z, closed_form=closed_form)
                for t in targets]

    fast = answers()
    batch = answers(closed_form=False)
    assert {b.reason for b in batch if not b.reachable} >= {"out of reach"}
    assert sum(b.reachable for b in batch) > n // 4
    assert fast == batch


def test_the_last_search_is_recognised_only_by_arguments_that_cannot_change():
    bounds = [-90.0, 90.0]
    assert search_grid(80.0, bounds, 1.0).values[-1] == -90.0
    bounds[0] = -45.0  # the same list object, changed: a new search
    assert search_grid(80.0, bounds, 1.0).values[-1] == -45.0
    fixed = (-60.0, 90.0)
    assert search_grid(80.0, fixed, 1.0) is search_grid(80.0, fixed, 1.0)
    assert search_grid(80.0, fixed, 1.0).values[-1] == -60.0


def test_the_nearest_arc_step_is_the_first_step_on_the_arcs_turn_by_turn():
    # the quick answer (a gap's ends) against the arcs taken turn by turn, on arcs of every width (one arc, two,
    # merged past 180, narrower than a step) and searches of every step and extent; None only defers to the other
    rng = np.random.default_rng(9)
    answered = 0
    for _ in range(40000):
        A = float(rng.choice([rng.uniform(0, 180), 180.000001, rng.uniform(170, 180), rng.uniform(0, 5)]))
        B = float(rng.choice([0.0, -1e-6, rng.uniform(0, A), rng.uniform(max(0.0, A - 3), A)]))
        B = min(B, A - 2e-6)
        d = float(rng.choice([1.0, 0.5, 2.5, 0.7, rng.uniform(0.05, 20), 45.0, 90.0]))
        theta0 = float(rng.uniform(-360, 360))
        m_min = int(rng.choice([-170, -90, 0, -5, rng.integers(-400, 1)]))
        m_max = int(rng.choice([10, 0, 90, 180, rng.integers(0, 401)]))
        quick = nearest_arc_step(theta0, A, B, d, m_min, m_max)
        if quick is not None:
            answered += 1
            assert quick == arc_step_by_turns(theta0, A, B, d, m_min, m_max)
    assert answered > 20000
    # a search like the bench's ([-90, 90] at 1 degree from 80: steps -170..10), theta0 in the gap around 0
    # (-40, 40): up to the gap's top at step 5 first; from -35, up is past the range and down it is, at -5
    assert nearest_arc_step(35.0, 120.0, 40.0, 1.0, -170, 10) == 5 == arc_step_by_turns(35.0, 120.0, 40.0, 1.0,
                                                                                        -170, 10)
    assert nearest_arc_step(-35.0, 120.0, 40.0, 1.0, -170, 10) == -5 == arc_step_by_turns(-35.0, 120.0, 40.0, 1.0,
                                                                                          -170, 10)
