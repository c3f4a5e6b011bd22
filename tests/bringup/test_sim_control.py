"""The simulator's controls for a watching person: pause holds the clock yet serves the graph, a new scene lays
the same blocks out as another seed does, the moving target's path can change mid-run."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from armsight.bringup.sim_control import SimControl
from armsight.bringup.sim_world import open_sim_world
from armsight.bringup.world import WorldOptions
from armsight.errors import ConfigError
from armsight.graph import Graph
from armsight.robot.profile_registry import get_profile
from armsight.sim.moving_target import CarrierDriver, CarrierPath, PathSpec
from armsight.sim.scenario import ScenarioConfig, layout_blocks

JETARM = get_profile("jetarm")
LABELS = ["red", "green", "blue", "red"]


class ResetRecorder:
    def __init__(self) -> None:
        self.resets = 0

    def scene_reset(self) -> None:
        self.resets += 1


@pytest.fixture(scope="module")
def world():
    scenario = ScenarioConfig(seed=0, labels=LABELS, moving_target="green", overview_camera=False)
    w = open_sim_world(WorldOptions(profile=JETARM, scenario=scenario))
    yield w
    w.close()


def test_pause_holds_the_clock_and_still_serves_the_graph(world):
    graph = Graph(world.clock)
    control = SimControl(world, graph)
    advance = control.advance(world.clock.sleep)
    control.pause(True)
    served = []

    def visitor() -> None:
        served.append(graph.call_soon_threadsafe(lambda: world.clock.now()).result(timeout=30))
        graph.call_soon_threadsafe(lambda: control.pause(False)).result(timeout=30)

    t0 = world.clock.now()
    thread = threading.Thread(target=visitor)
    thread.start()
    advance(0.1)  # returns only once the visitor has resumed the run
    thread.join(30)
    assert served == [t0]  # answered while paused, at the paused instant
    assert control.paused is False
    assert world.clock.now() == pytest.approx(t0 + 0.1, abs=0.005)
    graph.close()


def test_a_new_scene_lays_the_same_blocks_out_as_its_seed_does(world):
    app = ResetRecorder()
    control = SimControl(world, Graph(world.clock), app=app)
    status = control.new_scene(7)
    assert status["seed"] == 7 and status["scenes"] == 1 and app.resets == 1
    want = sorted((p.label, round(p.position[0], 3), round(p.position[1], 3))
                  for p in layout_blocks(ScenarioConfig(seed=7, labels=LABELS)))
    got = sorted((b.label, round(float(b.position[0]), 3), round(float(b.position[1]), 3))
                 for b in world.sim.ground_truth().blocks)
    assert got == want
    with pytest.raises(ConfigError):
        control.new_scene("seven")  # type: ignore[arg-type]
    assert control.seed == 7


def test_the_moving_target_path_changes_mid_run(world):
    driver = CarrierDriver(world.sim, CarrierPath(PathSpec(kind="circle", speed=0.05, size=0.04)))
    driver.update(world.clock.now())
    control = SimControl(world, Graph(world.clock), driver=driver)
    before = control.status()["path"]
    assert before["kind"] == "circle" and len(before["points"]) > 100 and before["target"] is not None
    after = control.set_path("figure8", 0.1, 0.05)["path"]
    assert (after["kind"], after["speed"], after["radius"]) == ("figure8", 0.1, 0.05)
    ys = np.array(after["points"])[:, 1]
    assert ys.max() - ys.min() == pytest.approx(0.1, abs=0.005)  # the figure eight spans twice its size across
    assert control.set_path("still")["path"]["kind"] == "still"
    for bad in ({"kind": "zigzag"}, {"speed": -1.0}, {"radius": 0.0}):
        with pytest.raises(ConfigError):
            control.set_path(**bad)
    assert control.status()["path"]["kind"] == "still"  # a refused change changes nothing
    control.set_path("random_walk", 0.05)
    walk = control.status()["path"]["points"]
    control.new_scene(3)  # a new scene's seed draws a new walk too
    assert driver.path.spec.seed == 3 and control.status()["path"]["points"] != walk
    with pytest.raises(ConfigError):
        SimControl(world, Graph(world.clock)).set_path("circle")  # no moving target in that run
