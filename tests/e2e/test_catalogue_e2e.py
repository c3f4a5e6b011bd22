"""A new colour and another arm end to end in the simulator: data only, no code."""

import json
import shutil

import numpy as np
import pytest
import yaml

from armsight.cli.main import main
from armsight.config.catalogue import catalogue_for, default_catalogue_path
from armsight.config.lab_config import default_lab_config_path
from armsight.eval.sorting import _app_settings, run_scene
from armsight.robot.kinematics import forward_kinematics_pulses
from armsight.robot.profile_registry import get_profile

pytestmark = pytest.mark.e2e

# A free spot the arm reaches: across the base from the tag row (tag2's mirror image in y).
YELLOW_PLACE = [-0.006, -0.16, 0.015]
# The vendor's yellow range, as the vendor's lab_config.yaml has it.
VENDOR_YELLOW = {"min": [195, 110, 146], "max": [255, 177, 184]}


@pytest.fixture(scope="module")
def yellow_dir(tmp_path_factory):
    """A --config-dir with a yellow entry in catalogue.yaml and a yellow range in lab_config.yaml; a small
    default scene (one red block, two yellow ones)."""
    d = tmp_path_factory.mktemp("yellow")
    cat = yaml.safe_load(default_catalogue_path().read_text())
    for entry in cat["labels"].values():
        entry["scene_count"] = 0
    cat["labels"]["red"]["scene_count"] = 1
    cat["labels"]["yellow"] = {"kind": "color", "lab": "yellow", "draw_bgr": [0, 220, 255],
                               "sim_rgb": [0.97, 0.9, 0.55], "place": YELLOW_PLACE, "scene_count": 2}
    (d / "catalogue.yaml").write_text(yaml.safe_dump(cat, sort_keys=False))
    lab = yaml.safe_load(default_lab_config_path().read_text())
    ranges = lab["/**"]["ros__parameters"]["color_range_list"]
    ranges.pop("yellow", None)
    ranges["yellow"] = VENDOR_YELLOW
    (d / "lab_config.yaml").write_text(yaml.safe_dump(lab, sort_keys=False))
    return d


def test_a_new_colour_is_spawned_detected_and_sorted_onto_its_place(yellow_dir):
    cat = catalogue_for(yellow_dir)
    assert cat.scene_labels() == ["red", "yellow", "yellow"]
    profile = get_profile("jetarm")
    spec, settings = _app_settings(profile, yellow_dir)
    assert "yellow" in settings.targets and settings.places["yellow"] == tuple(YELLOW_PLACE)
    r = run_scene(3, 0, 60.0, spec, settings, profile=profile, catalogue=cat)
    yellows = [pos for label, pos, _ in r.final if label == "yellow"]
    assert len(yellows) == 2  # the simulator spawned them
    placed = [e for e in r.events if e["result"] == "placed"]
    assert sorted(e["label"] for e in placed) == ["red", "yellow", "yellow"]  # the detector saw them
    px, py, pz = YELLOW_PLACE
    # On its place position, one on the other (the simulator's ground truth).
    assert all(np.hypot(x - px, y - py) < 0.02 for x, y, _ in yellows)
    assert sorted(round((z - pz) / cat.block_size) for _, _, z in yellows) == [0, 1]
    assert r.placed_correctly == 3


def test_eval_sorting_scores_the_new_colour(yellow_dir, capsys):
    assert main(["eval", "sorting", "--seeds", "1", "--first-seed", "5", "--touching-pairs", "0",
                 "--duration", "60", "--config-dir", str(yellow_dir), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["blocks"] == 3 and out["placed_correctly"] == 3 and out["deterministic"] is True


def test_a_colour_whose_lab_entry_is_missing_is_refused_at_start(yellow_dir, tmp_path, capsys):
    d = tmp_path / "cfg"
    shutil.copytree(yellow_dir, d)
    lab = yaml.safe_load((d / "lab_config.yaml").read_text())
    del lab["/**"]["ros__parameters"]["color_range_list"]["yellow"]
    (d / "lab_config.yaml").write_text(yaml.safe_dump(lab))
    assert main(["run", "color_sorting", "--config-dir", str(d), "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "catalogue.yaml" in err and "labels.yellow.lab" in err


def test_the_rail_arm_plans_paths_and_sorts(tmp_path, capsys):
    rail = get_profile("jetarm_rail")
    assert main(["run", "path_planning", "--profile", "jetarm_rail", "--target", "0.15,0.05,0.04,80",
                 "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["steps"] == ["base", "arm", "lower"] and summary["ended"] == "done"
    # The rail's pulses put the tool on the target through the rail's kinematics, not the fixed base's.
    on_rail = forward_kinematics_pulses(summary["reached_pulses"], rail).position
    on_base = forward_kinematics_pulses(summary["reached_pulses"], get_profile("jetarm")).position
    assert np.allclose(on_rail, (0.15, 0.05, 0.04), atol=0.01) and not np.allclose(on_base, on_rail, atol=0.03)

    from armsight.apps import load_app
    from armsight.apps.color_sorting import Settings
    from armsight.apps.flags import FlagContext, resolve
    from armsight.bringup.launch import RunOptions, run_app
    from armsight.bringup.world import WorldOptions, open_world
    from armsight.sim.scenario import ScenarioConfig

    # The shipped transform.yaml is the fixed base's calibration: the rail's camera pose comes from its own
    # forward kinematics.
    settings = resolve(Settings(mapping="kinematics"), FlagContext(profile=rail))
    world = open_world(WorldOptions(profile=rail, robot="sim", seed=2,
                                    scenario=ScenarioConfig(seed=2, labels=["red", "blue", "tag3"])))
    try:
        assert world.sim.profile is rail and world.profile is rail
        res = run_app(load_app("color_sorting"), settings, world, RunOptions(duration=60.0, quiet=True))
        blocks = world.sim.ground_truth().blocks
    finally:
        world.close()
    assert res.summary["placed"] == 3
    places = catalogue_for(None).place_positions
    for b in blocks:
        px, py, _ = places[b.label]
        assert np.hypot(b.position[0] - px, b.position[1] - py) < 0.02, b.label
