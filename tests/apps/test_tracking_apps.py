import numpy as np
import pytest

from armsight.apps import app_names, flags, load_app
from armsight.apps._tracking import search_window
from armsight.apps.face_tracking import FACE_START_PULSES, load_cascade
from armsight.apps.kcf_tracking import parse_roi
from armsight.errors import ConfigError
from armsight.robot.kinematics import camera_pose_pulses
from armsight.robot.profile_registry import get_profile
from armsight.sim.model import FACE_HOME

JETARM = get_profile("jetarm")

TRACKERS = ["color_tracking", "tag_tracking", "kcf_tracking", "face_tracking"]


def _settings(name, argv):
    spec = load_app(name)
    return flags.from_args(spec.settings_type, flags.parser_for(spec.settings_type).parse_args(argv))


def test_the_trackers_are_registered():
    assert set(TRACKERS) <= set(app_names())
    assert "_tracking" not in app_names()


def test_flags_are_validated():
    assert _settings("color_tracking", ["--color", "green"]).lab_range.name == "green"
    with pytest.raises(ConfigError):
        _settings("color_tracking", ["--color", "purple"])
    assert _settings("tag_tracking", ["--tag-id", "2"]).tag_id == 2
    with pytest.raises(ConfigError):
        _settings("tag_tracking", ["--tag-id", "-1"])
    assert _settings("kcf_tracking", ["--roi", "10,20,30,40"]).roi == (10, 20, 30, 40)
    for bad in ("10,20,30", "a,b,c,d", "10,20,4,4", "-5,0,20,20"):
        with pytest.raises(ConfigError):
            parse_roi(bad)


def _tracker(name, argv):
    s = _settings(name, argv)
    return s.tracker_settings(s.tracker)


def test_the_course_controller_is_a_flag_with_the_courses_gains_and_limits():
    for name in TRACKERS:
        assert _tracker(name, []).controller == "predictive"
    tag = _tracker("tag_tracking", ["--controller", "course"])
    kcf = _tracker("kcf_tracking", ["--controller", "course"])
    assert tag.controller == kcf.controller == "course"
    assert (tag.gains.base.P, tag.gains.height.P) == (0.092, 0.00008)
    assert (kcf.gains.base.P, kcf.gains.height.P) == (0.05, 0.00006)
    assert tag.base_pulse_range == (200, 800)
    face = _tracker("face_tracking", ["--controller", "course"])
    assert face.active_y_axis == "height" and face.height_range_m == (0.23, 0.30)
    assert _tracker("face_tracking", []).active_y_axis == "pitch"
    with pytest.raises(SystemExit):
        _settings("tag_tracking", ["--controller", "fuzzy"])


def test_latency_flags():
    t = _tracker("color_tracking", ["--servo-lag", "0.09", "--camera-latency", "0.05"])
    assert (t.servo_lag_s, t.camera_latency_s) == (0.09, 0.05)
    assert _tracker("color_tracking", []).servo_lag_s == 0.075
    with pytest.raises(ConfigError):
        _settings("tag_tracking", ["--servo-lag", "2"])


def test_face_start_pose_looks_at_the_simulated_face():
    T = camera_pose_pulses(FACE_START_PULSES, profile=JETARM)
    d = np.asarray(FACE_HOME) - T[:3, 3]
    miss = np.linalg.norm(d - (d @ T[:3, 2]) * T[:3, 2])
    assert miss < 0.01 and d @ T[:3, 2] > 0.2


def test_haar_cascade_ships_with_opencv():
    assert not load_cascade().empty()


def test_search_window_is_clipped_and_centred():
    pts = np.array([[100.0, 100.0], [120.0, 120.0]])
    x, y, w, h = search_window(pts, (480, 640), margin=3.0, pad=0)
    assert (x + w / 2, y + h / 2) == (110, 110) and w == 60
    x, y, w, h = search_window(np.array([[0.0, 0.0], [10.0, 10.0]]), (480, 640), pad=0)
    assert x == 0 and y == 0
    assert search_window(np.array([[700.0, 500.0], [710.0, 510.0]]), (480, 640)) is None
