"""The tracking apps' moving target: one path plan for run and eval, and `armsight run` moving it."""

import argparse
import json

import numpy as np
import pytest

from armsight.apps import load_app
from armsight.apps.base import AppSpec, MovingTarget
from armsight.apps.face_tracking import FACE_START_PULSES
from armsight.bringup import launch as launch_module
from armsight.bringup.moving_target import (
    apply_sim_defaults,
    default_roi,
    pixel_box,
    plan_from_args,
    sim_camera,
    target_plan,
    tracking_apps,
)
from armsight.cli.main import main
from armsight.config.catalogue import default_catalogue
from armsight.errors import ConfigError
from armsight.robot.kinematics import camera_pose_pulses
from armsight.robot.profile_registry import get_profile
from armsight.sim.model import FACE_HOME
from armsight.sim.moving_target import CarrierPath

JETARM = get_profile("jetarm")


def _project(p_world, T, K):
    p_cam = T[:3, :3].T @ (np.asarray(p_world) - T[:3, 3])
    uv = K @ p_cam
    return uv[:2] / uv[2]


def sim_K():
    return sim_camera().K


def plan_for(app, **kwargs):
    return target_plan(load_app(app), profile=JETARM, **kwargs)


def test_pixel_box_bounds_the_pixels_in_whole_pixels():
    assert pixel_box(np.array([[297.5, 217.5], [342.5, 262.5]])) == (297, 217, 45, 45)
    assert pixel_box(np.array([[10.2, 20.7], [12.0, 20.9], [11.0, 25.1]])) == (10, 20, 2, 5)


def test_the_default_region_is_the_cube_seen_through_the_given_camera():
    plan = plan_for("kcf_tracking")
    x, y, w, h = default_roi(plan)
    assert 30 < w < 120 and 30 < h < 120  # a 3 cm cube a hand's width below the camera
    # a camera with twice the focal length and the same centre sees it twice as large
    tele = sim_camera()
    K = tele.K.copy()
    K[0, 0] *= 2
    K[1, 1] *= 2
    x2, y2, w2, h2 = default_roi(plan, type(tele)(K=K, D=tele.D, width=tele.width, height=tele.height))
    assert w2 == pytest.approx(2 * w, abs=2) and h2 == pytest.approx(2 * h, abs=2)


@pytest.mark.parametrize("app", ["color_tracking", "tag_tracking", "kcf_tracking"])
def test_table_paths_are_centred_on_the_start_view_at_block_top_height(app):
    plan = plan_for(app, radius=0.03)
    assert plan.path.plane == "table" and plan.path.size == 0.03
    assert tuple(plan.start_pulses) == tuple(JETARM.poses.home)
    top = np.asarray(plan.path.centre) + plan.target_offset
    assert top[2] == pytest.approx(default_catalogue().block_size)
    # the path's centre (the top face) is seen at the image centre from the start pose
    u, v = _project(top, camera_pose_pulses(plan.start_pulses, profile=JETARM), sim_K())
    assert (u, v) == (pytest.approx(320, abs=0.5), pytest.approx(240, abs=0.5))


def test_face_path_is_upright_around_the_face_home():
    plan = plan_for("face_tracking")
    assert plan.path.plane == "upright" and plan.path.centre == tuple(FACE_HOME)
    assert plan.start_pulses == FACE_START_PULSES


def test_still_stands_at_the_path_start():
    path = CarrierPath(plan_for("color_tracking", path="still").path)
    assert not path.moving(3.0)
    np.testing.assert_allclose(path.pose(5.0).position, path.pose(0.0).position)


def test_bad_plans_name_the_flag():
    for kwargs, key in [({"app": load_app("color_sorting")}, "--app"), ({"path": "zigzag"}, "--path"),
                        ({"speed": -0.1}, "--speed"), ({"speed": float("nan")}, "--speed"),
                        ({"radius": 0.0}, "--radius")]:
        with pytest.raises(ConfigError) as exc:
            target_plan(**{"app": load_app("color_tracking"), **kwargs}, profile=JETARM)
        assert exc.value.key == key


def test_an_app_is_a_tracker_by_its_spec_not_its_name():
    spec = AppSpec(name="my_follower", summary="follows", create=lambda g, c, s: None,
                   moving_target=MovingTarget("table", start_pulses=(500, 600, 200, 100, 500), roi_flag="box"))
    plan = target_plan(spec, profile=JETARM)
    assert plan.app == "my_follower" and plan.path.plane == "table"
    assert plan.start_pulses == (500, 600, 200, 100, 500)
    ns = argparse.Namespace(box=None)
    apply_sim_defaults(plan, ns)
    assert ns.box == ",".join(map(str, default_roi(plan)))
    with pytest.raises(ConfigError, match="plane"):
        target_plan(AppSpec(name="x", summary="x", create=lambda g, c, s: None, moving_target=MovingTarget("sky")),
                    profile=JETARM)


def test_kcf_gets_the_target_box_as_its_region_and_others_nothing():
    plan = plan_for("kcf_tracking")
    ns = argparse.Namespace(roi=None)
    apply_sim_defaults(plan, ns)
    x, y, w, h = (int(v) for v in ns.roi.split(","))
    assert x == default_roi(plan)[0]
    top = CarrierPath(plan.path).pose(0.0).position + plan.target_offset
    u, v = _project(top, camera_pose_pulses(plan.start_pulses, profile=JETARM), sim_K())
    assert x < u < x + w and y < v < y + h
    given = argparse.Namespace(roi="1,2,30,40")
    apply_sim_defaults(plan, given)
    assert given.roi == "1,2,30,40"
    other = argparse.Namespace(roi=None)
    apply_sim_defaults(plan_for("color_tracking"), other)
    assert other.roi is None


def test_path_flags_are_ignored_with_a_warning_off_the_simulator():
    ns = argparse.Namespace(path="figure8", speed=None, radius=0.02, seed=0, profile=JETARM)
    plan, warning = plan_from_args(load_app("color_tracking"), ns, is_sim=False)
    assert plan is None and "--path" in warning and "--radius" in warning and "--speed" not in warning
    no_flags = argparse.Namespace(path=None, speed=None, radius=None, profile=JETARM)
    assert plan_from_args(load_app("color_tracking"), no_flags, is_sim=False) == (None, None)
    plan, warning = plan_from_args(load_app("color_tracking"), ns, is_sim=True)
    assert warning is None and plan.path.kind == "figure8" and plan.path.size == 0.02 and plan.path.speed == 0.05


@pytest.fixture
def truth(monkeypatch):
    """Per frame of the run's wrist camera: the ground truth just after the carrier was moved for it."""
    records = []
    real_open = launch_module.open_world

    class Recording:
        def __init__(self, inner, cell):
            self.inner, self.cell = inner, cell

        def read(self):
            frame = self.inner.read()
            records.append(self.cell.ground_truth())
            return frame

        def close(self):
            self.inner.close()

        def __getattr__(self, name):
            return getattr(self.inner, name)

    def open_world(options):
        world = real_open(options)
        world.camera = Recording(world.camera, world.sim)
        return world

    monkeypatch.setattr(launch_module, "open_world", open_world)
    return records


def _summary(out):
    return json.loads(out.strip().splitlines()[-1])["summary"]


def test_run_moves_the_target_and_the_app_follows_it(truth, capsys):
    assert main(["run", "color_tracking", "--duration", "4", "--json"]) == 0
    summary = _summary(capsys.readouterr().out)
    assert summary["acquisitions"] == 1 and summary["losses"] == 0 and summary["frames"] > 30
    plan = plan_for("color_tracking")
    start, end = truth[0].target.position, truth[-1].target.position
    # it waited at the path's start while the arm went to the start pose, then went round the circle
    np.testing.assert_allclose(start, CarrierPath(plan.path).pose(0.0).position, atol=1e-6)
    assert np.linalg.norm(end - start) > 0.03
    centre = np.asarray(plan.path.centre)
    for gt in truth[::10]:
        assert np.hypot(*(gt.target.position - centre)[:2]) == pytest.approx(plan.path.size, abs=1e-3)
    # and the camera kept it near the image centre, where a camera still at the start pose would not
    u, v = _project(end + plan.target_offset, truth[-1].T_world_cam, truth[-1].K)
    assert np.hypot(u - 320, v - 240) < 60
    u0, v0 = _project(end + plan.target_offset, camera_pose_pulses(plan.start_pulses, profile=JETARM), sim_K())
    assert np.hypot(u0 - 320, v0 - 240) > 80


def test_kcf_run_without_a_region_tracks_the_target(truth, capsys):
    assert main(["run", "kcf_tracking", "--duration", "3.5", "--json"]) == 0
    summary = _summary(capsys.readouterr().out)
    assert summary["acquisitions"] == 1 and summary["losses"] == 0 and summary["lost_frames"] == 0
    assert np.linalg.norm(truth[-1].target.position - truth[0].target.position) > 0.03


def test_still_target_does_not_move(truth, capsys):
    assert main(["run", "color_tracking", "--duration", "2", "--path", "still"]) == 0
    np.testing.assert_allclose(truth[-1].target.position, truth[0].target.position)


def test_bad_path_flags_are_one_line_errors(capsys):
    assert main(["run", "color_tracking", "--speed", "-1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--speed" in err
    assert main(["run", "tag_tracking", "--radius", "0"]) == 2
    assert "--radius" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["run", "color_tracking", "--path", "zigzag"])


def test_only_trackers_take_path_flags(capsys):
    assert set(tracking_apps()) == {"color_tracking", "tag_tracking", "kcf_tracking", "face_tracking"}
    with pytest.raises(SystemExit):
        main(["run", "camera_view", "--path", "circle"])
