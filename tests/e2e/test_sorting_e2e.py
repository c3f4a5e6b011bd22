"""Colour sorting end to end in the simulator: small scenes, a few simulated seconds each."""

import io
from dataclasses import dataclass, replace

import numpy as np
import pytest

from armsight.apps import load_app
from armsight.apps.base import AppSpec
from armsight.apps.color_sorting import ColorSorting, Settings
from armsight.apps.flags import FlagContext, resolve
from armsight.bringup.launch import RunOptions, RunResult, run_app
from armsight.bringup.world import WorldOptions, open_world
from armsight.config.catalogue import default_catalogue
from armsight.graph.messages import SetBool, SetStringList, Trigger
from armsight.robot.profile_registry import get_profile

JETARM = get_profile("jetarm")
PLACE_POSITIONS = default_catalogue().place_positions

pytestmark = pytest.mark.e2e


def sorting_settings(**changes):
    return replace(resolve(Settings(), FlagContext(profile=JETARM)), **changes)


def sim(labels, seed=0, **kw):
    from armsight.sim.scenario import ScenarioConfig

    scenario = ScenarioConfig(seed=seed, labels=labels, **kw)
    return open_world(WorldOptions(profile=JETARM, robot="sim", seed=seed, scenario=scenario))


def test_three_blocks_are_sorted_onto_their_place_positions(capsys):
    world = sim(["red", "green", "tag1"])
    try:
        res = run_app(load_app("color_sorting"), sorting_settings(), world, RunOptions(duration=40.0))
        blocks = world.sim.ground_truth().blocks
    finally:
        world.close()
    assert res.summary["placed"] == 3 and res.summary["ended"] == "done"
    for b in blocks:
        px, py, pz = PLACE_POSITIONS[b.label]
        assert abs(b.position[0] - px) < 0.02 and abs(b.position[1] - py) < 0.02, b
        assert abs(b.position[2] - pz) < 0.004, b
    out = capsys.readouterr().out
    assert "block 1 of 3" in out and "block 3 of 3" in out and "done: 3 placed, 0 skipped" in out


class Driven(ColorSorting):
    """The sorting node driven through its services, as the course's app drives it."""

    script: list = []

    def start(self):
        super().start()
        for name, req in self.script:
            resp = self.graph.call_service(f"/color_sorting/{name}", req)
            assert resp.success, (name, resp.message)


def driven_spec(script):
    cls = type("DrivenNow", (Driven,), {"script": script})
    return AppSpec("color_sorting", "driven", lambda g, ctx, s: cls(g, ctx, s))


def test_set_target_red_moves_only_red():
    world = sim(["red", "green", "blue"], seed=1)
    before = {b.label: b.position.copy() for b in world.sim.ground_truth().blocks}
    script = [("enter", Trigger.Request()), ("set_target", SetStringList.Request(["red"])),
              ("enable_sorting", SetBool.Request(True))]
    try:
        res = run_app(driven_spec(script), sorting_settings(autostart=False), world,
                      RunOptions(duration=30.0, quiet=True))
        after = {b.label: b.position for b in world.sim.ground_truth().blocks}
    finally:
        world.close()
    assert [r["label"] for r in res.summary["results"]] == ["red"]
    px, py, _ = PLACE_POSITIONS["red"]
    assert np.hypot(after["red"][0] - px, after["red"][1] - py) < 0.02
    for label in ("green", "blue"):
        assert np.linalg.norm(after[label] - before[label]) < 0.001, label


def test_the_app_exits_when_the_heartbeat_stops():
    world = sim([])
    script = [("enter", Trigger.Request()), ("heartbeat", SetBool.Request(True))]
    try:
        res = run_app(driven_spec(script), sorting_settings(autostart=False, heartbeat_timeout=2.0), world,
                      RunOptions(duration=20.0, quiet=True))
    finally:
        world.close()
    assert res.summary["ended"] == "heartbeat lost"
    assert 2.0 <= res.sim_seconds < 2.5


def test_a_block_that_slips_is_noticed_and_picked_again(monkeypatch, capsys):
    from armsight.apps import pick_place

    real = pick_place.Manipulator.holding
    calls = []

    def first_grasp_slips(self):
        calls.append(1)
        if len(calls) == 1:
            # The block drops out right after the lift; the fingers then close on nothing.
            self.app.move_gripper(0.1, self.profile.gripper.open_pulse)
            self.app.graph.clock.sleep(0.4)
            self.app.move_gripper(0.2, JETARM.gripper.cube_closed_pulse)
            self.app.graph.clock.sleep(0.4)
            # The clock moved under the executor: have the servo controller read the servos now.
            self.app.graph.get_node("controller_manager").publish_state()
        return real(self)

    monkeypatch.setattr(pick_place.Manipulator, "holding", first_grasp_slips)
    world = sim(["blue"], seed=2)
    try:
        res = run_app(load_app("color_sorting"), sorting_settings(), world, RunOptions(duration=30.0))
        block = world.sim.ground_truth().blocks[0]
    finally:
        world.close()
    out = capsys.readouterr().out
    assert "slipped from the gripper; trying again" in out and "(attempt 2)" in out
    assert res.summary["placed"] == 1 and res.summary["results"][0]["attempts"] == 2
    px, py, _ = PLACE_POSITIONS["blue"]
    assert np.hypot(block.position[0] - px, block.position[1] - py) < 0.02


def test_a_block_lost_after_slipping_is_skipped_with_the_reason(monkeypatch, capsys):
    import mujoco

    from armsight.apps import pick_place

    world = sim(["green"], seed=3)
    cell = world.sim
    real = pick_place.Manipulator.holding

    def drops_out_of_reach(self):
        # The block falls off the table's work area while lifted (moved there directly in the simulator).
        name = cell.ground_truth().blocks[0].name
        adr = cell.model.jnt_qposadr[cell.model.body(name).jntadr[0]]
        cell.data.qpos[adr:adr + 3] = (0.32, -0.2, 0.015)
        mujoco.mj_forward(cell.model, cell.data)
        self.app.move_gripper(0.2, JETARM.gripper.cube_closed_pulse)
        cell.advance(0.3)
        self.app.graph.get_node("controller_manager").publish_state()
        return real(self)

    monkeypatch.setattr(pick_place.Manipulator, "holding", drops_out_of_reach)
    try:
        res = run_app(load_app("color_sorting"), sorting_settings(), world, RunOptions(duration=20.0))
    finally:
        world.close()
    assert res.summary["placed"] == 0 and res.summary["ended"] == "done"
    assert res.summary["results"][0]["result"] == "skipped"
    assert "lost" in res.summary["results"][0]["reason"]
    assert "green skipped (lost" in capsys.readouterr().out


@dataclass
class BlockedDescent:
    """One run whose first descent the app judged blocked: its result, what it printed, the gripper's pulse at
    each check of a descent, and each pick's plan."""

    res: RunResult
    out: str
    gripper_at_checks: list[int]
    plans: list


@pytest.fixture(scope="module")
def blocked_descent():
    """A red block whose first descent is judged blocked (the arm read back short of the grasp once), run once for
    every test of a blocked descent."""
    from armsight.apps import pick_place

    real_reached, real_pick = pick_place.Manipulator.reached, pick_place.Manipulator.pick
    gripper_at_checks, plans = [], []

    def record(self, plan, *a, **k):
        plans.append(plan)
        return real_pick(self, plan, *a, **k)

    def first_descent_blocked(self, pose, *a, **k):
        gripper_at_checks.append(self.app.read_pulses()[10])
        return False if len(gripper_at_checks) == 1 else real_reached(self, pose, *a, **k)

    out = io.StringIO()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pick_place.Manipulator, "pick", record)
        mp.setattr(pick_place.Manipulator, "reached", first_descent_blocked)
        world = sim(["red"], seed=4)
        try:
            res = run_app(load_app("color_sorting"), sorting_settings(), world, RunOptions(duration=30.0, stdout=out))
        finally:
            world.close()
    return BlockedDescent(res, out.getvalue(), gripper_at_checks, plans)


def test_a_descent_stopped_short_backs_off_without_closing_and_tries_again(blocked_descent):
    from armsight.apps import pick_place

    res = blocked_descent.res
    assert "a finger met something on the way down; trying again" in blocked_descent.out
    assert res.summary["placed"] == 1 and res.summary["results"][0]["attempts"] == 2
    # The gripper was still open when the descent was judged: it never closed on the first try.
    assert blocked_descent.gripper_at_checks[0] < JETARM.gripper.cube_closed_pulse - pick_place.EMPTY_MARGIN


def test_a_blocked_grasp_is_tried_again_along_the_other_axis(blocked_descent):
    # Whatever the finger met is still there on the next try: the retry closes along the other axis (or
    # opens narrower), not the same way again.
    from armsight.apps import pick_place
    from armsight.robot.grasp import FINGER_WIDTH_M, NARROW_FOOTPRINTS_M, WIDE_FOOTPRINT_M, Grasp, avoided

    res, plans = blocked_descent.res, blocked_descent.plans
    assert res.summary["placed"] == 1 and res.summary["results"][0]["attempts"] == 2
    assert len(plans) == 2
    first, second = plans
    along = {None: WIDE_FOOTPRINT_M, **dict(zip(pick_place.NARROW_OPEN_PULSES, NARROW_FOOTPRINTS_M, strict=True))}
    as_grasp = [Grasp(p.finger_yaw, p.open_pulse, (along[p.open_pulse], FINGER_WIDTH_M)) for p in plans]
    assert not avoided(as_grasp[1], [as_grasp[0]])
    assert (first.finger_yaw, first.open_pulse) != (second.finger_yaw, second.open_pulse)


def sort_with_detector(detector_type, labels, seed, options, arrange=None):
    """A sorting run over another detector (``detector_type(cfg, mapping, labels)``, built once the camera is
    known; ``arrange(world)`` moves things first): the detectors made, the result and where each block ended up."""
    made = []

    def factory(cfg, mapping, labels):
        made.append(detector_type(cfg, mapping, labels))
        return made[-1]

    spec = AppSpec("color_sorting", "over another detector",
                   lambda g, ctx, s: ColorSorting(g, ctx, s, detector=factory))
    world = sim(labels, seed=seed)
    try:
        if arrange is not None:
            arrange(world)
        res = run_app(spec, sorting_settings(), world, options)
        blocks = {b.label: b.position for b in world.sim.ground_truth().blocks}
    finally:
        world.close()
    return made, res, blocks


def test_the_sorting_loop_runs_over_whatever_detector_it_is_given():
    from armsight.apps.table_view import block_detector

    class OnlyTags:
        """Another detector: the block detector's tag blocks only (colour blocks are not its kind)."""

        def __init__(self, cfg, mapping, labels):
            self.inner = block_detector(cfg, mapping, labels)
            self.frames = 0

        def detect(self, bgr):
            self.frames += 1
            return [o for o in self.inner.detect(bgr) if o.kind == "tag"]

    # The red block is invisible to this detector, so no grasp can keep clear of it: a scene where it lies
    # well away from the tag (11 cm) rather than where a wide-open finger might come down on its corner.
    made, res, blocks = sort_with_detector(OnlyTags, ["red", "tag2"], 10, RunOptions(duration=30.0, quiet=True))
    assert len(made) == 1 and made[0].frames > 0
    assert [(r["label"], r["result"]) for r in res.summary["results"]] == [("tag2", "placed")]
    px, py, _ = PLACE_POSITIONS["tag2"]
    assert np.hypot(blocks["tag2"][0] - px, blocks["tag2"][1] - py) < 0.02
    rx, ry, _ = PLACE_POSITIONS["red"]
    assert np.hypot(blocks["red"][0] - rx, blocks["red"][1] - ry) > 0.05


def test_a_block_beside_the_work_area_is_seen_but_not_sorted():
    from armsight.apps.color_sorting import WORK_AREA_MARGIN_M
    from armsight.apps.table_view import block_detector
    from armsight.geometry.work_area import WORK_AREA_CENTRE, WORK_AREA_HALF_SIZE, in_work_area
    from armsight.vision.sorting_detector import SortingDetector

    class WideRegion:
        """The apps' block detector looking 100 px beyond the work area's region, so that it sees beside the area
        as a camera that sits off its nominal pose does; notes what it finds outside the area."""

        def __init__(self, cfg, mapping, labels):
            self.inner = block_detector(cfg, mapping, labels)
            self.inner.detector = SortingDetector(cfg.lab, mapping, replace(self.inner.config, roi_margin_px=100))
            self.outside = []

        def detect(self, bgr):
            found = self.inner.detect(bgr)
            self.outside += [o.label for o in found if not in_work_area(o.position[:2], -WORK_AREA_MARGIN_M)]
            return found

    # The red block 3 cm beyond the area's right-hand edge (its near side 1.5 cm beyond): within reach, not sorted.
    beside = (WORK_AREA_CENTRE[0], WORK_AREA_CENTRE[1] - WORK_AREA_HALF_SIZE[1] - 0.03, 0.015)
    log = io.StringIO()
    made, res, blocks = sort_with_detector(
        WideRegion, ["red", "green"], 5, RunOptions(duration=30.0, verbose=True, stdout=io.StringIO(), stderr=log),
        arrange=lambda world: world.sim.place_block("block0_red", beside))
    assert len(made) == 1 and "red" in made[0].outside  # the detector did see it
    assert log.getvalue().count("ignoring what is seen outside the work area, first red") == 1
    assert [(r["label"], r["result"]) for r in res.summary["results"]] == [("green", "placed")]
    assert np.linalg.norm(blocks["red"] - beside) < 0.001
