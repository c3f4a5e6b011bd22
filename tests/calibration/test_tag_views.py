"""The shared tag-at-many-poses loop and least squares of calibrate servos and hand-eye."""

from __future__ import annotations

import numpy as np
import pytest

from armsight.calibration.tag_views import levenberg_marquardt, observe_tag_views, read_pulses, rms_px, se3_exp


def test_levenberg_marquardt_finds_a_nonlinear_minimum_and_reports_the_start():
    t = np.linspace(0.0, 2.0, 40)
    y = 2.5 * np.exp(-1.3 * t) + 0.2

    def residual(x):
        return x[0] * np.exp(-x[1] * t) + x[2] - y

    x, r, before = levenberg_marquardt(residual, np.array([1.0, 0.5, 0.0]), np.full(3, 1e-7))
    np.testing.assert_allclose(x, [2.5, 1.3, 0.2], atol=1e-5)
    assert np.abs(r).max() < 1e-6 < np.abs(before).max()


def test_se3_exp_is_a_rigid_motion():
    T = se3_exp(np.array([0.0, 0.0, np.pi / 2, 0.1, 0.0, 0.0]))
    np.testing.assert_allclose(T[:3, :3] @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(T[:3, 3], [0.1, 0.0, 0.0])
    assert rms_px(np.array([3.0, 4.0, 0.0, 0.0])) == pytest.approx(np.sqrt(12.5))


class _Bus:
    def __init__(self, reads):
        self.reads = list(reads)
        self.moves = []

    def move(self, duration, targets):
        self.moves.append([p for _, p in targets][:5])

    def read_positions(self, ids):
        r = self.reads.pop(0) if len(self.reads) > 1 else self.reads[0]
        return dict(zip(ids, r, strict=True))


class _Clock:
    def sleep(self, s):
        pass


class _World:
    def __init__(self, profile, reads, frames):
        self.profile, self.bus, self.clock = profile, _Bus(reads), _Clock()
        self.camera = type("C", (), {"read": lambda s: frames.pop(0) if frames else None})()


def test_reads_are_averaged():
    from armsight.robot.profile_registry import get_profile

    w = _World(get_profile("jetarm"), [[500, 500, 200, 50, 500], [501, 499, 201, 51, 500]], [])
    np.testing.assert_allclose(read_pulses(w, reads=2), [500.5, 499.5, 200.5, 50.5, 500])


def test_a_pose_without_the_tag_is_skipped_and_the_arm_goes_back_to_observe():
    from armsight.robot.profile_registry import get_profile

    profile = get_profile("jetarm")
    blank = type("F", (), {"image": np.full((480, 640, 3), 255, np.uint8)})()
    w = _World(profile, [list(profile.poses.observation)], [blank] * 20)
    views, used = observe_tag_views(w, [profile.poses.observation], frames=3, reads=2)
    assert views == [] and used == []
    assert w.bus.moves[-1] == list(profile.poses.observation)
