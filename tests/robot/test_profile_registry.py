"""The robot profile registry: the shipped YAML files, their validation and the variant's inheritance."""

import dataclasses

import numpy as np
import pytest
import yaml

from armsight.errors import ConfigError
from armsight.robot import profile_registry as reg
from armsight.robot.profile_registry import get_profile, parse_profile, profile_names


def _doc(name="jetarm"):
    doc, file = reg._merged_document(name, ())
    return doc, file


def test_the_shipped_profiles():
    assert profile_names() == ["jetarm", "jetarm_rail"]
    for name in profile_names():
        assert get_profile(name).name == name


def test_profiles_are_read_once():
    assert get_profile("jetarm") is get_profile("jetarm")


def test_the_jetarm_numbers(tmp_path):
    p = get_profile("jetarm")
    assert p.arm_servo_ids == (1, 2, 3, 4, 5) and p.gripper.servo_id == 10
    assert [j.sign for j in p.joints] == [1.0, -1.0, -1.0, -1.0, 1.0]
    assert [j.offset_deg for j in p.joints] == [0.0, -90.0, 0.0, -90.0, 0.0]
    assert all((j.deg_per_pulse, j.pulse_min, j.pulse_max, j.pulse_centre) == (0.24, 0, 1000, 500) for j in p.joints)
    assert (p.gripper.open_pulse, p.gripper.cube_closed_pulse, p.gripper.full_closed_pulse) == (200, 540, 700)
    assert p.links.base_height == 0.10314916202 and p.links.tool_length == 0.05445583202 + 0.112
    assert p.poses.observation == (500, 520, 210, 50, 500) and p.poses.home == (500, 560, 130, 115, 500)
    assert p.T_tool_cam[0, 3] == -0.101 and p.T_tool_cam[2, 3] == 0.05


def test_the_rail_differs_only_in_its_base_height():
    a, b = get_profile("jetarm"), get_profile("jetarm_rail")
    assert b.links.base_height == 0.16314916202
    assert dataclasses.replace(b.links, base_height=a.links.base_height) == a.links
    assert b.joints == a.joints and b.gripper == a.gripper and b.poses == a.poses
    assert np.array_equal(a.T_tool_cam, b.T_tool_cam)


def test_an_unknown_profile_is_refused_with_the_list():
    with pytest.raises(ConfigError, match="jetarm, jetarm_rail") as e:
        get_profile("ur5")
    assert e.value.key == "--profile" and e.value.value == "ur5"


@pytest.mark.parametrize("change, key", [
    (lambda d: d["joints"][1].update(colour="red"), "joints[1].colour"),
    (lambda d: d["joints"][0].pop("pulse_centre"), "joints[0].pulse_centre"),
    (lambda d: d["joints"][2].update(pulse_max="lots"), "joints[2].pulse_max"),
    (lambda d: d["joints"][2].update(pulse_min=True), "joints[2].pulse_min"),
    (lambda d: d["gripper"].update(open_pulse=200.5), "gripper.open_pulse"),
    (lambda d: d["links"].pop("tool"), "links.tool"),
    (lambda d: d.update(wheels=4), "wheels"),
    (lambda d: d["poses"].update(home=[500, 560]), "poses.home"),
    (lambda d: d["poses"].update(observation=[500, 520, 210, 50, 1500]), "poses.observation"),
    (lambda d: d.update(T_tool_cam=[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]), "T_tool_cam"),
    (lambda d: d["joints"][3].update(sign=0.5), "joints[3].sign"),
])
def test_a_bad_profile_names_the_file_and_the_key(change, key):
    doc, file = _doc()
    doc = yaml.safe_load(yaml.safe_dump(doc))  # a deep copy
    change(doc)
    with pytest.raises(ConfigError) as e:
        parse_profile(doc, file)
    assert e.value.key == key and e.value.file == file


def test_a_variant_inherits_and_overrides_nested_keys():
    base = {"a": {"x": 1, "y": 2}, "b": [1, 2]}
    assert reg._merge(base, {"a": {"y": 3}, "b": [3]}) == {"a": {"x": 1, "y": 3}, "b": [3]}
    assert base == {"a": {"x": 1, "y": 2}, "b": [1, 2]}


def test_the_profiles_ship_with_the_package():
    import tomllib
    from pathlib import Path

    data = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())
    assert "robot/profiles/*.yaml" in data["tool"]["setuptools"]["package-data"]["armsight"]
