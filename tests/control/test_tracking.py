import math

import numpy as np
import pytest

from armsight.control.pid import KCF_TRACKING_GAINS, TAG_TRACKING_GAINS
from armsight.control.tracking import ArmTracker, TrackerSettings
from armsight.errors import ConfigError
from armsight.geometry.table_mapping import world_to_pixel
from armsight.robot.ik import solve_ik
from armsight.robot.kinematics import camera_pose_pulses, forward_kinematics_pulses
from armsight.robot.profile_registry import get_profile
from armsight.sim.workcell import wrist_camera_model

JETARM = get_profile("jetarm")

HOME = JETARM.poses.home
SIZE = (640, 480)
COURSE = TrackerSettings(controller="course")


def ik_solver(position, pitch, pitch_range, resolution, current):
    """The pitch search in its simplest form, for these tests (the app uses /kinematics/set_pose_target)."""
    for d in np.arange(0.0, max(pitch_range[1] - pitch, pitch - pitch_range[0]) + 1e-9, resolution):
        for p in (pitch + d, pitch - d) if d else (pitch,):
            if pitch_range[0] <= p <= pitch_range[1]:
                sols = solve_ik(position, p, profile=JETARM)
                if len(sols):
                    pulses = JETARM.pulses(sols)
                    best = pulses[np.argmin(np.abs(pulses - np.asarray(current)).sum(axis=1))]
                    return [int(round(v)) for v in best]
    return None


def never(*_args):
    return None


def test_centred_target_holds_still():
    t = ArmTracker(HOME, ik_solver, COURSE, profile=JETARM)
    cmd = t.step((320, 240), SIZE, now=0.0)
    assert cmd.pulses[0] == 500
    assert np.abs(np.array(cmd.pulses) - np.array(HOME)).max() <= 1


def test_target_right_turns_the_base_right_by_the_course_gain():
    t = ArmTracker(HOME, ik_solver, TrackerSettings(gains=TAG_TRACKING_GAINS, controller="course"), profile=JETARM)
    cmd = t.step((320 + 100, 240), SIZE, now=0.0)
    # output = P (SetPoint - feedback) = 0.092 * -100 pulses, added to the base
    assert t.base == pytest.approx(500 - 9.2)
    assert cmd.pulses[0] == 491
    assert cmd.error_px == (100.0, 0.0)


def test_target_below_pulls_the_reach_in():
    t = ArmTracker(HOME, ik_solver, TrackerSettings(gains=KCF_TRACKING_GAINS, controller="course"), profile=JETARM)
    r0 = t.reach
    cmd = t.step((320, 240 + 100), SIZE, now=0.0)
    assert t.reach == pytest.approx(r0 - 0.006)
    pose = forward_kinematics_pulses(cmd.pulses, profile=JETARM)
    assert math.hypot(*pose.position[:2]) == pytest.approx(r0 - 0.006, abs=0.002)
    assert pose.position[2] == pytest.approx(t.height, abs=0.002)  # the tool height is kept


def test_unreachable_moves_the_base_only():
    t = ArmTracker(HOME, never, COURSE, profile=JETARM)
    cmd = t.step((0, 0), SIZE, now=0.0)
    assert not cmd.reached
    assert cmd.pulses[1:] == tuple(HOME[1:])
    assert cmd.pulses[0] > 500


def test_base_and_reach_stay_inside_their_ranges():
    s = COURSE
    t = ArmTracker(HOME, ik_solver, s, profile=JETARM)
    for k in range(2000):
        t.step((640, 0), SIZE, now=k / 30)
    assert t.base == s.base_pulse_range[0]
    assert t.reach == pytest.approx(s.reach_range_m[1])


def test_closed_loop_on_a_still_target_converges():
    # a crude camera: the target's pixel offset shrinks as the base and reach move toward it
    t = ArmTracker(HOME, ik_solver, COURSE, profile=JETARM)
    target_base, target_reach = 540.0, t.reach + 0.02
    px_per_pulse, px_per_m = 1.8, 2000.0
    for k in range(200):
        x = 320 - (target_base - t.base) * px_per_pulse
        y = 240 - (target_reach - t.reach) * px_per_m
        t.step((x, y), SIZE, now=k / 30)
    assert t.base == pytest.approx(target_base, abs=0.5)
    assert t.reach == pytest.approx(target_reach, abs=5e-4)


def test_height_mode_moves_the_tool_up_and_down_inside_the_courses_range():
    start = [500, 676, 204, 154, 500]  # tool near (0.13, 0, 0.25), looking forward and a little down
    t = ArmTracker(start, ik_solver, TrackerSettings(y_axis="height", controller="course"),
                   profile=JETARM)
    z0, r0 = t.height, t.reach
    cmd = t.step((320, 240 - 100), SIZE, now=0.0)  # target above centre: raise the tool
    assert t.height == pytest.approx(z0 + 0.008)
    pose = forward_kinematics_pulses(cmd.pulses, profile=JETARM)
    assert pose.position[2] == pytest.approx(z0 + 0.008, abs=0.002)
    assert math.hypot(*pose.position[:2]) == pytest.approx(r0, abs=0.002)
    for k in range(1, 500):
        t.step((320, 0), SIZE, now=k / 30)
    assert t.height == pytest.approx(0.30)
    for k in range(500, 1000):
        t.step((320, 480), SIZE, now=k / 30)
    assert t.height == pytest.approx(0.23)


# ---------------------------------------------------------------- the predictive controller

CAMERA = wrist_camera_model()
TOP = 0.03  # the tracked face's height (a block's top)


class LaggingArm:
    """A plant for the trackers: the camera sees a world point through an arm that carries out each
    command ``lag`` seconds late (a line through the commands, as the tracker assumes, unless ``steps``:
    then each command is reached in one jump ``lag`` after it was sent)."""

    def __init__(self, lag, steps=False):
        self.lag = lag
        self.steps = steps
        self.commands = [(-1e9, np.asarray(HOME, dtype=float))]

    def command(self, t, pulses):
        self.commands.append((t, np.asarray(pulses, dtype=float)))

    def pulses_at(self, t):
        t = t - self.lag
        times = [c[0] for c in self.commands]
        k = int(np.searchsorted(times, t, side="right"))
        if k == len(times) or self.steps:
            return self.commands[k - 1][1]
        (t0, p0), (t1, p1) = self.commands[k - 1], self.commands[k]
        return p0 + (t - t0) / (t1 - t0) * (p1 - p0)

    def pixel(self, t, point):
        return world_to_pixel(point, CAMERA, camera_pose_pulses(self.pulses_at(t), JETARM))


def start_point():
    T = camera_pose_pulses(HOME, JETARM)
    return T[:3, 3] + (TOP - T[2, 3]) / T[2, 2] * T[:3, 2]  # where the start view's axis meets the top face


def circle(t, radius=0.04, speed=0.05):
    a = speed / radius * t
    return start_point() + radius * np.array([np.cos(a), np.sin(a), 0.0])


def follow(settings, path, lag=0.075, seconds=8.0, steps=False, read_back=False):
    """Errors (px, from the image centre) of a tracker following ``path`` through a LaggingArm (told where
    the arm was, in whole pulses, with ``read_back``)."""
    t = ArmTracker(HOME, ik_solver, settings, profile=JETARM, camera=CAMERA)
    arm = LaggingArm(lag, steps)
    errs = []
    for k in range(int(seconds * 30)):
        now = k / 30
        uv = arm.pixel(now, path(now))
        errs.append(float(np.hypot(uv[0] - 320, uv[1] - 240)))
        read = [int(round(p)) for p in arm.pulses_at(now)] if read_back else None
        arm.command(now, t.step((float(uv[0]), float(uv[1])), SIZE, now=now, arm_pulses=read).pulses)
    return np.array(errs)


def predictive(**kw):
    return TrackerSettings(target_height_m=TOP, **kw)


def test_image_jacobian_is_how_the_loops_move_the_target():
    t = ArmTracker(HOME, ik_solver, predictive(), profile=JETARM, camera=CAMERA)
    J = t.image_jacobian()
    p = start_point()
    uv0 = world_to_pixel(p, CAMERA, camera_pose_pulses(HOME, JETARM))
    turned = list(HOME)
    turned[0] += 10
    uv = world_to_pixel(p, CAMERA, camera_pose_pulses(turned, JETARM))
    assert uv - uv0 == pytest.approx(10 * J[:, 0], abs=0.5)
    t.step((320, 240), SIZE, now=0.0)  # centred: nothing to do, the pose is kept
    reached = ik_solver((0.01 + t.reach, 0.0, t.height), t.pitch, (t.pitch - 20, t.pitch + 20), 1.0, HOME)
    uv = world_to_pixel(p, CAMERA, camera_pose_pulses(reached, JETARM))
    assert uv - uv0 == pytest.approx(0.01 * J[:, 1], rel=0.1, abs=1.0)


def rms(errs):
    return float(np.sqrt(np.mean(np.asarray(errs) ** 2)))


def test_a_still_target_off_centre_is_centred_in_a_few_frames_without_overshoot():
    errs = follow(predictive(), lambda t: start_point() + np.array([0.02, -0.015, 0.0]), seconds=3.0,
                  read_back=True)
    assert errs[0] > 50
    assert np.all(np.diff(errs[:7]) <= 0)  # closing in, frame by frame
    # the step limit: one frame's command moves the target at most max_step_px (12) in the image
    assert errs[0] - errs[3] <= 3 * 12 + 1
    assert errs[8:].max() < 6  # no big swing past the target
    assert rms(errs[-30:]) < 3  # whole pulses: a base pulse moves the view by 2 px


def test_predictive_follows_a_circle_far_closer_than_the_course():
    course = follow(TrackerSettings(controller="course"), circle)[60:]
    pred = follow(predictive(), circle, read_back=True)[60:]
    assert rms(course) > 15  # the course's P loops trail the target (the eval's 21-23 px)
    assert rms(pred) < 3.0
    assert rms(pred) < rms(course) / 6


def test_the_feed_forward_and_the_latency_compensation_each_matter():
    full = rms(follow(predictive(), circle, read_back=True)[60:])
    no_ff = rms(follow(predictive(fit_order=0), circle, read_back=True)[60:])  # no velocity: position only
    no_curve = rms(follow(predictive(fit_order=1), circle, read_back=True)[60:])  # a straight line ahead
    no_lag = rms(follow(predictive(servo_lag_s=0.0), circle, read_back=True)[60:])  # aimed at now, not ahead
    assert no_ff > 4 * full
    assert no_curve > 2 * full
    assert no_lag > 3 * full


@pytest.mark.parametrize("lag,steps", [(0.05, False), (0.1, False), (0.15, False), (0.1, True)])
def test_a_lag_unlike_the_model_still_tracks_with_the_read_back(lag, steps):
    # the arm carries commands out 50-150 ms late (or each in one jump), the tracker assumes 75 ms
    errs = follow(predictive(), circle, lag=lag, steps=steps, read_back=True)[60:]
    assert rms(errs) < 8.0
    assert errs.max() < 15


def test_without_the_read_back_a_longer_lag_than_the_model_runs_away():
    # why the app passes the read-back: the commands' model alone puts a lagging camera ahead of itself
    # (the target's estimate then moves with the camera), and the loop swings
    model_only = rms(follow(predictive(), circle, lag=0.1)[60:])
    read = rms(follow(predictive(), circle, lag=0.1, read_back=True)[60:])
    assert model_only > 4 * read


def test_predictive_is_a_pure_function_of_its_inputs():
    a = follow(predictive(), circle, seconds=3.0)
    b = follow(predictive(), circle, seconds=3.0)
    assert np.array_equal(a, b)


def test_losing_the_target_forgets_its_velocity():
    t = ArmTracker(HOME, ik_solver, predictive(), profile=JETARM, camera=CAMERA)
    for k in range(10):
        t.step((320 + 3 * k, 240), SIZE, now=k / 30)  # moving right
    t.lost()
    cmd = t.step((320, 240), SIZE, now=20 / 30)  # found again, centred: no velocity carried over
    assert abs(cmd.pulses[0] - t.base) < 1 and t.camera_state(1.0)[0] == pytest.approx(t.base, abs=1)
    before = t.base
    assert t.step((320, 240), SIZE, now=21 / 30).pulses[0] == pytest.approx(before, abs=1)


def test_predictive_needs_the_camera():
    t = ArmTracker(HOME, ik_solver, predictive(), profile=JETARM)
    with pytest.raises(ConfigError):
        t.step((330, 240), SIZE, now=0.0)


def test_pitch_mode_tilts_the_tool_in_place():
    start = [500, 676, 204, 154, 500]
    t = ArmTracker(start, ik_solver, TrackerSettings(y_axis="pitch", target_depth_m=0.3), profile=JETARM,
                   camera=CAMERA)
    p0 = forward_kinematics_pulses(start, profile=JETARM)
    J = t.image_jacobian()
    assert J[1, 1] < 0  # more pitch (tilting down) moves the target up the image
    cmd = t.step((320, 240 - 60), SIZE, now=0.0)  # above centre: tilt up
    pose = forward_kinematics_pulses(cmd.pulses, profile=JETARM)
    assert pose.pitch_deg < p0.pitch_deg - 1
    assert np.linalg.norm(pose.position - p0.position) < 0.004  # the tool stays (to a pulse's worth)


def test_settings_are_checked():
    for bad in ({"controller": "fuzzy"}, {"y_axis": "roll"}, {"servo_lag_s": -0.1}, {"fit_order": 3},
                {"controller": "course", "y_axis": "pitch"}):
        with pytest.raises(ConfigError):
            TrackerSettings(**bad)
