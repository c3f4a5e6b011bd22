import numpy as np
import pytest

from armsight.errors import ConfigError
from armsight.robot.kinematics import camera_pose_pulses
from armsight.robot.profile_registry import get_profile
from armsight.sim.moving_target import (
    PATH_KINDS,
    CarrierDriver,
    CarrierPath,
    DrivenCamera,
    PathSpec,
    tracking_plane_centre,
)

JETARM = get_profile("jetarm")


def _offsets(path: CarrierPath, seconds: float = 20.0, dt: float = 0.01) -> np.ndarray:
    return np.array([path.offset(t) for t in np.arange(0.0, seconds, dt)])


def test_plane_centre_is_on_the_optical_axis_of_the_home_pose():
    c = tracking_plane_centre(0.02, profile=JETARM)
    T = camera_pose_pulses(JETARM.poses.home, profile=JETARM)
    d = c - T[:3, 3]
    assert c[2] == pytest.approx(0.02)
    assert np.cross(d / np.linalg.norm(d), T[:3, 2]) == pytest.approx(np.zeros(3), abs=1e-9)
    assert 0.15 < c[0] < 0.25 and abs(c[1]) < 1e-9  # in front of the base, on its axis


@pytest.mark.parametrize("kind", ["circle", "figure8", "random_walk"])
def test_paths_move_at_the_chosen_speed_and_stay_inside_their_size(kind):
    path = CarrierPath(PathSpec(kind=kind, speed=0.05, size=0.04, seed=1))
    xy = _offsets(path)
    speed = np.linalg.norm(np.diff(xy, axis=0), axis=1) / 0.01
    assert speed == pytest.approx(0.05, rel=2e-3)
    assert np.linalg.norm(xy, axis=1).max() <= 0.04 + 1e-9


def test_circle_has_its_radius():
    xy = _offsets(CarrierPath(PathSpec(kind="circle", size=0.04)))
    assert np.linalg.norm(xy, axis=1) == pytest.approx(0.04, abs=1e-6)


def test_stop_and_go_stops_and_goes():
    path = CarrierPath(PathSpec(kind="stop_and_go", speed=0.05, go_s=2.0, stop_s=1.0))
    assert path.moving(0.5) and not path.moving(2.5) and path.moving(3.5)
    assert path.offset(2.2) == pytest.approx(path.offset(2.9))
    assert path.distance(6.0) == pytest.approx(0.05 * 4.0)


def test_random_walk_is_seeded():
    a = _offsets(CarrierPath(PathSpec(kind="random_walk", seed=7)), 5.0)
    b = _offsets(CarrierPath(PathSpec(kind="random_walk", seed=7)), 5.0)
    c = _offsets(CarrierPath(PathSpec(kind="random_walk", seed=8)), 5.0)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_pose_is_centre_plus_offset():
    spec = PathSpec(kind="figure8", centre=(0.2, 0.01, 0.03), yaw_deg=15.0)
    pose = CarrierPath(spec).pose(1.3)
    assert pose.position[2] == 0.03 and pose.yaw_deg == 15.0
    assert pose.position[:2] == pytest.approx(np.array([0.2, 0.01]) + CarrierPath(spec).offset(1.3))


def test_bad_specs_raise():
    with pytest.raises(ConfigError):
        PathSpec(kind="spiral")
    with pytest.raises(ConfigError):
        PathSpec(speed=-1.0)
    assert set(PATH_KINDS) == {"circle", "figure8", "random_walk", "stop_and_go"}


class _FakeWorkcell:
    def __init__(self):
        self.calls = []

    def set_carrier_pose(self, position, yaw_deg):
        self.calls.append((np.asarray(position).copy(), yaw_deg))


def test_driver_moves_the_carrier_from_its_start_time():
    cell = _FakeWorkcell()
    path = CarrierPath(PathSpec(kind="circle", centre=(0.2, 0.0, 0.0)))
    driver = CarrierDriver(cell, path)
    driver.update(10.0)
    driver.update(11.0)
    assert cell.calls[0][0] == pytest.approx(path.pose(0.0).position)
    assert cell.calls[1][0] == pytest.approx(path.pose(1.0).position)
    with pytest.raises(ConfigError):
        CarrierDriver(object(), path)


def test_driver_waits_at_the_start_until_started():
    cell = _FakeWorkcell()
    path = CarrierPath(PathSpec(kind="circle"))
    driver = CarrierDriver(cell, path, autostart=False)
    driver.update(3.0)
    driver.update(4.0)
    driver.start(4.0)
    driver.update(5.0)
    assert cell.calls[0][0] == pytest.approx(path.pose(0.0).position)
    assert cell.calls[1][0] == pytest.approx(path.pose(0.0).position)
    assert cell.calls[2][0] == pytest.approx(path.pose(1.0).position)


def test_driven_camera_moves_the_carrier_before_each_frame():
    cell = _FakeWorkcell()

    class Clock:
        t = 0.0

        def now(self):
            return self.t

    class Cam:
        def read(self):
            return len(cell.calls)

        def close(self):
            pass

    clock = Clock()
    cam = DrivenCamera(Cam(), CarrierDriver(cell, CarrierPath(PathSpec())), clock)
    assert cam.read() == 1
    clock.t = 0.5
    assert cam.read() == 2


def test_upright_paths_move_in_y_and_z():
    spec = PathSpec(kind="circle", centre=(0.33, 0.0, 0.22), plane="upright")
    path = CarrierPath(spec)
    ps = np.array([path.pose(t).position for t in np.arange(0.0, 5.0, 0.1)])
    assert ps[:, 0] == pytest.approx(0.33)
    assert np.ptp(ps[:, 1]) > 0.07 and np.ptp(ps[:, 2]) > 0.07
    with pytest.raises(ConfigError):
        PathSpec(plane="wall")
