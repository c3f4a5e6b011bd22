"""The LAB tuner's file work: what the vendor's format cannot hold is refused, a save keeps the file's other
keys and the old file as .bak, and a proposed range covers the sampled pixels."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armsight.config.lab_config import default_lab_config_path, load_lab_config
from armsight.errors import ConfigError
from armsight.web import lab_tuner

VENDOR_FILE = """\
/**:
  ros__parameters:
    color_range_list:
      red:
        min: [9, 146, 146]
        max: [160, 187, 207]
      green:
        min: [72, 49, 128]
        max: [203, 113, 197]
    other_key: keep me
"""


@pytest.fixture
def lab_file(tmp_path):
    p = tmp_path / "lab_config.yaml"
    p.write_text(VENDOR_FILE)
    return p


def test_a_save_keeps_other_keys_and_the_old_file(lab_file):
    cfg = lab_tuner.updated(load_lab_config(lab_file), {"colors": {"red": {"min": [10, 140, 140],
                                                                           "max": [170, 190, 210]}}})
    back = lab_tuner.save(cfg, lab_file)
    assert back["red"].lower == (10, 140, 140) and back["green"].upper == (203, 113, 197)
    assert "other_key: keep me" in lab_file.read_text()
    assert "min: [10, 140, 140]" in lab_file.read_text()  # flow lists, as the vendor writes them
    assert (lab_file.parent / "lab_config.yaml.bak").read_text() == VENDOR_FILE
    assert load_lab_config(lab_file)["red"].lower == (10, 140, 140)


@pytest.mark.parametrize("body, says", [
    ({"colors": {"red": {"min": [9, 146, 146.5], "max": [160, 187, 207]}}}, "integers in 0..255"),
    ({"colors": {"red": {"min": [9, 146, 300], "max": [160, 187, 207]}}}, "integers in 0..255"),
    ({"colors": {"red": {"min": [200, 146, 146], "max": [160, 187, 207]}}}, "min exceeds max on channel L"),
    ({"colors": {"red": {"min": [9, 146], "max": [160, 187, 207]}}}, "three integers"),
    ({"colors": {"red": {"min": [9, 146, 146], "max": [160, 187, 207], "mid": [1, 2, 3]}}}, "exactly 'min'"),
    ({"colors": {"dark red": {"min": [9, 146, 146], "max": [160, 187, 207]}}}, "ROS parameter name"),
    ({"ranges": {}}, "expected"),
])
def test_what_the_format_cannot_hold_is_refused_and_nothing_is_written(lab_file, body, says):
    with pytest.raises(ConfigError, match=says):
        lab_tuner.updated(load_lab_config(lab_file), body, str(lab_file))
    assert lab_file.read_text() == VENDOR_FILE
    assert not (lab_file.parent / "lab_config.yaml.bak").exists()


def test_a_new_colour_is_added_after_the_others(lab_file):
    cfg = lab_tuner.updated(load_lab_config(lab_file), {"colors": {"orange": {"min": [0, 0, 0],
                                                                              "max": [255, 255, 255]}}})
    assert cfg.names == ["red", "green", "orange"]


def test_a_proposed_range_covers_the_sampled_patch_and_not_its_surroundings():
    img = np.full((120, 160, 3), (200, 200, 200), np.uint8)
    img[40:80, 60:100] = (30, 30, 200)  # a red patch (BGR) on grey
    got = lab_tuner.propose(img, [65, 45, 30, 30])
    assert got["pixels"] == 900 and got["box"] == [65, 45, 30, 30]
    lab_red = cv2.cvtColor(np.uint8([[[30, 30, 200]]]), cv2.COLOR_BGR2LAB)[0, 0]
    lab_grey = cv2.cvtColor(np.uint8([[[200, 200, 200]]]), cv2.COLOR_BGR2LAB)[0, 0]
    lo, hi = np.array(got["min"]), np.array(got["max"])
    assert np.all(lo <= lab_red) and np.all(lab_red <= hi)
    assert not (np.all(lo <= lab_grey) and np.all(lab_grey <= hi))
    m = lab_tuner.mask(img, got["min"], got["max"])
    assert m[60, 80] == 255 and m[10, 10] == 0
    with pytest.raises(ConfigError):
        lab_tuner.propose(img, [500, 500, 10, 10])  # outside the image
    with pytest.raises(ConfigError):
        lab_tuner.mask(img, [1, 2], [3, 4, 5])


def test_the_tuner_never_saves_into_the_package(tmp_path):
    assert lab_tuner.save_path(None, None).name == "lab_config.yaml"
    assert lab_tuner.save_path(None, None).resolve() != default_lab_config_path().resolve()
    assert lab_tuner.save_path(None, tmp_path) == tmp_path / "lab_config.yaml"
    assert lab_tuner.save_path(tmp_path / "mine.yaml", tmp_path) == tmp_path / "mine.yaml"
