"""The workcell catalogue: the shipped file, its validation, --config-dir's override and the lab check."""

import tomllib
from pathlib import Path

import pytest
import yaml

from armsight.config.catalogue import (
    catalogue_for,
    default_catalogue,
    default_catalogue_path,
    load_catalogue,
    parse_catalogue,
)
from armsight.config.lab_config import load_lab_config
from armsight.errors import ConfigError


def _doc():
    return yaml.safe_load(default_catalogue_path().read_text())


def test_the_shipped_catalogue():
    cat = default_catalogue()
    assert cat.labels == ("red", "green", "blue", "tag1", "tag2", "tag3")
    assert cat.color_labels == ("red", "green", "blue") and cat.tag_labels == ("tag1", "tag2", "tag3")
    assert cat.block_size == 0.03
    assert cat.tag_ids == {"tag1": 1, "tag2": 2, "tag3": 3} and cat.label_of_tag(2) == "tag2"
    assert cat.place_positions["red"] == (0.064, 0.23, 0.015) and cat.place_positions["tag1"] == (-0.076, 0.16, 0.015)
    assert cat.scene_labels() == ["red", "red", "green", "green", "blue", "blue", "tag1", "tag2", "tag3"]
    assert cat.lab_range("green") == load_lab_config()["green"]
    assert default_catalogue() is default_catalogue()  # read once


@pytest.mark.parametrize("change, key", [
    (lambda d: d.update(colours={}), "colours"),
    (lambda d: d.update(block_size=0.5), "block_size"),
    (lambda d: d["labels"]["red"].update(shade=1), "labels.red.shade"),
    (lambda d: d["labels"]["red"].pop("place"), "labels.red.place"),
    (lambda d: d["labels"]["red"].update(kind="sphere"), "labels.red.kind"),
    (lambda d: d["labels"]["red"].update(tag_id=4), "labels.red.tag_id"),
    (lambda d: d["labels"]["green"].update(sim_rgb=[0.1, 2.0, 0.1]), "labels.green.sim_rgb"),
    (lambda d: d["labels"]["blue"].update(draw_bgr=[1, 2]), "labels.blue.draw_bgr"),
    (lambda d: d["labels"]["tag1"].update(tag_family="tag16h5"), "labels.tag1.tag_family"),
    (lambda d: d["labels"]["tag2"].update(scene_count=-1), "labels.tag2.scene_count"),
    (lambda d: d["labels"]["tag3"].pop("tag_id"), "labels.tag3.tag_id"),
])
def test_a_bad_catalogue_names_the_file_and_the_key(change, key):
    doc = _doc()
    change(doc)
    with pytest.raises(ConfigError) as e:
        parse_catalogue(doc, "catalogue.yaml")
    assert e.value.file == "catalogue.yaml" and e.value.key == key


def test_two_tags_with_one_id_are_refused():
    doc = _doc()
    doc["labels"]["tag3"]["tag_id"] = 1
    with pytest.raises(ConfigError, match="share a tag id"):
        parse_catalogue(doc, "catalogue.yaml")


def test_config_dir_wins_and_a_missing_lab_entry_is_refused(tmp_path):
    assert catalogue_for(tmp_path).labels == default_catalogue().labels  # no catalogue.yaml there: the shipped
    doc = _doc()
    doc["labels"]["purple"] = {"kind": "color", "lab": "purple", "draw_bgr": [200, 0, 200],
                               "sim_rgb": [0.5, 0.1, 0.5], "place": [0.1, -0.16, 0.015], "scene_count": 1}
    (tmp_path / "catalogue.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    with pytest.raises(ConfigError) as e:
        catalogue_for(tmp_path)
    assert e.value.key == "labels.purple.lab" and e.value.file == str(tmp_path / "catalogue.yaml")
    assert "purple" in load_catalogue(tmp_path / "catalogue.yaml").labels  # the file itself is valid
    lab = yaml.safe_load(Path(load_lab_config().source).read_text())
    lab["/**"]["ros__parameters"]["color_range_list"]["purple"] = {"min": [0, 150, 50], "max": [255, 200, 110]}
    (tmp_path / "lab_config.yaml").write_text(yaml.safe_dump(lab))
    cat = catalogue_for(tmp_path)
    assert cat.labels[-1] == "purple" and cat.lab_range("purple").lower == (0, 150, 50)


def test_the_catalogue_ships_with_the_package():
    data = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())
    patterns = data["tool"]["setuptools"]["package-data"]["armsight"]
    assert "config/defaults/*.yaml" in patterns and default_catalogue_path().name == "catalogue.yaml"
