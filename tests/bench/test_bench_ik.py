import numpy as np

from armsight.bench.ik import _ikpy_errors_mm, goals, ikpy_chain, random_targets, run
from armsight.robot.kinematics import fk_position_pitch
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")


def test_targets_are_above_the_table_inside_the_pitch_range_and_seeded():
    t, a = random_targets(50, seed=3, profile=JETARM)
    pos, pitch = fk_position_pitch(a, profile=JETARM)
    assert t.shape == (50, 3) and np.allclose(t, pos)
    assert (t[:, 2] > 0).all() and ((pitch >= -90) & (pitch <= 90)).all()
    assert np.array_equal(random_targets(50, seed=3, profile=JETARM)[0], t)


def test_ikpy_chain_has_our_forward_kinematics():
    chain = ikpy_chain(JETARM)
    rng = np.random.default_rng(0)
    lo = np.array([j.lower_deg for j in JETARM.joints])
    hi = np.array([j.upper_deg for j in JETARM.joints])
    for a in rng.uniform(lo, hi, size=(10, 5)):
        ours, _ = fk_position_pitch(a, profile=JETARM)
        theirs = chain.forward_kinematics(np.r_[0.0, np.radians(a), 0.0])[:3, 3]
        assert np.allclose(ours, theirs, atol=1e-12)


def test_small_run_reports_the_issue_keys():
    out = run(n_targets=20, seed=0, repeat=1, with_ikpy=False, profile=JETARM)
    for key in ("targets", "us_per_search_median", "ikpy_us_per_search_median", "speedup_vs_ikpy",
                "roundtrip_max_err_mm", "roundtrip_max_err_mm_int_pulses"):
        assert key in out
    assert out["targets"] == 20 and out["ours_solved"] == 20
    assert out["roundtrip_max_err_mm"] <= 0.1


def test_ikpy_is_timed_like_ours_the_median_of_the_repeats_per_target():
    class Chain:  # counts the solves; the answer is the target itself
        calls = 0

        def inverse_kinematics(self, target, initial_position):
            Chain.calls += 1
            return target

        def forward_kinematics(self, q):
            T = np.eye(4)
            T[:3, 3] = q
            return T

    targets = np.zeros((4, 3))
    errs, times = _ikpy_errors_mm(Chain(), targets, np.zeros(7), repeat=5)
    assert Chain.calls == 20 and len(times) == 4 and np.all(errs == 0.0)


def test_the_goal_keys_compare_with_the_issues_goals():
    # issue 16: speedup_vs_ikpy >= 500 and us_per_search_median <= 20, in one run
    assert goals(21.34, 446.4) == {"meets_speedup": False, "required_speedup": 500.0, "meets_us_per_search": False,
                                   "required_us_per_search": 20.0}
    assert goals(20.0, 500.0)["meets_speedup"] and goals(20.0, 500.0)["meets_us_per_search"]
    assert not goals(19.0, 499.9)["meets_speedup"] and not goals(20.01, 600.0)["meets_us_per_search"]
