"""Short end-to-end runs of the tracking apps in the simulator (a few simulated seconds each)."""

import numpy as np
import pytest

from armsight.eval.tracking import run_tracking
from armsight.robot.profile_registry import get_profile
from armsight.sim.moving_target import CarrierPose

JETARM = get_profile("jetarm")

pytestmark = pytest.mark.e2e


@pytest.mark.parametrize("app", ["color_tracking", "tag_tracking", "kcf_tracking", "face_tracking"])
def test_tracker_follows_a_slow_target(app):
    run = run_tracking(app, path="circle", speed=0.02, radius=0.03, duration=4.0, settle=1.5, profile=JETARM)
    m = run.metrics
    assert m["frames"] >= 70  # 2.5 s at 30 frames per second
    assert m["lost_frames"] == 0
    # the target moves ~65 px around the image centre's circle; following keeps it well inside that
    assert m["rms_err_px"] < 35
    assert m["latency_ms_median"] is not None and m["latency_ms_median"] > 0
    # the arm did follow: it moved on (almost) every frame after the start
    assert len(run.probe.latencies_s) >= m["frames"]
    assert run.app.window_topics() == {"result_image": f"/{run.app.get_name()}/result_image"}


class OutOfViewFor:
    """The target at the path's start, taken far out of view between ``gone`` seconds, then back."""

    def __init__(self, path, gone=(1.0, 2.0)):
        self.path = path
        self.gone = gone

    def pose(self, t):
        p = self.path.pose(0.0)
        if self.gone[0] <= t < self.gone[1]:
            return CarrierPose(position=p.position + np.array([0.0, 0.6, 0.0]), yaw_deg=p.yaw_deg)
        return p


@pytest.mark.parametrize("app", ["color_tracking", "tag_tracking", "kcf_tracking"])
def test_target_leaving_the_view_is_reported_lost_and_reacquired(app):
    run = run_tracking(app, duration=3.5, settle=0.0, wrap_path=OutOfViewFor, profile=JETARM)
    events = [e["event"] for e in run.app.events if e.get("event") in ("acquired", "lost")]
    assert events == ["acquired", "lost", "acquired"]
    st = run.app.state
    assert st.losses == 1 and st.acquisitions == 2
    # lost for about the second the target was away (30 frames), found on every frame before and after
    assert 25 <= run.metrics["lost_frames"] <= 33
    last = [r.center is not None for r in list(st.records)[-30:]]
    assert all(last)
    if app == "kcf_tracking":
        assert run.app.reselections >= 1  # KCF was started again on the returned target
    # back on target: the still target is centred again by the end
    final = run.probe.truth[-1][2]
    assert np.hypot(final[0] - 320, final[1] - 240) < 30


def test_predictive_tracker_keeps_a_target_at_5cm_s_far_closer_than_the_courses_loops():
    # the setting (circle, 5 cm/s), shortened: the course's P loops trail the target by ~20 px
    kw = dict(path="circle", speed=0.05, radius=0.04, duration=6.0, settle=2.0, profile=JETARM)
    pred = run_tracking("tag_tracking", **kw).metrics
    course = run_tracking("tag_tracking", app_args=["--controller", "course"], **kw).metrics
    assert course["rms_err_px"] > 15 and course["slow_rms_px"] > 15  # lag, not noise
    assert pred["rms_err_px"] < course["rms_err_px"] / 5
    assert pred["p95_err_px"] < 6 and pred["lost_frames"] == course["lost_frames"] == 0
    # the pipeline's delay on the sim clock: the command at the frame's time, the servos ~75 ms behind it
    assert pred["frame_to_command_ms_median"] == 0.0
    assert 50 <= pred["servo_lag_ms"]["1"] <= 100
    # the same seed, the same run (bar the wall-clock latency)
    again = run_tracking("tag_tracking", **kw).metrics
    assert {k: v for k, v in again.items() if k != "latency_ms_median"} == \
        {k: v for k, v in pred.items() if k != "latency_ms_median"}
