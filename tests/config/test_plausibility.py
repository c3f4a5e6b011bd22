"""Issue 15 item 10: configs that parse but cannot describe the arm are named, the shipped and vendor ones not."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from armsight.config.calibration_file import CalibrationConfig, read_calibration
from armsight.config.lab_config import LabRange, load_lab_config
from armsight.config.plausibility import calibration_warnings, lab_warnings, transform_warnings
from armsight.config.transform_file import read_transform
from armsight.geometry.axis_correction import AxisCorrection


def test_the_shipped_files_and_the_vendor_ranges_raise_no_warning():
    assert transform_warnings(read_transform()) == []
    assert calibration_warnings(read_calibration()) == []
    assert lab_warnings(list(load_lab_config().ranges.values())) == []


def test_the_vendors_example_corrections_are_plausible():
    vendor = CalibrationConfig(pixel=AxisCorrection([0.009, -0.006, 0], [1, 0.97, 1]),
                               kinematics=AxisCorrection([0.003, 0.006, 0], [1, 1.05, 1]))
    assert calibration_warnings(vendor) == []


def test_a_tag_22_m_away_is_named_with_its_distance():
    cfg = read_transform()
    far = replace(cfg, tag_t_cam=cfg.tag_t_cam / np.linalg.norm(cfg.tag_t_cam) * 22.7)
    (text,) = transform_warnings(far)
    assert "22.7 m from the camera" in text and "extristric" in text


def test_a_tag_behind_the_camera_is_named():
    cfg = read_transform()
    behind = replace(cfg, tag_t_cam=cfg.tag_t_cam * np.array([1, 1, -1]))
    (text,) = transform_warnings(behind)
    assert "behind the camera" in text


def test_a_work_area_out_of_reach_is_named():
    cfg = read_transform()
    pose = cfg.white_area_pose_world.copy()
    pose[0, 3] = 3.0
    (text,) = transform_warnings(replace(cfg, white_area_pose_world=pose))
    assert "white_area_pose_world" in text and "reach" in text


def test_a_5_m_offset_and_a_doubled_scale_are_named_by_section():
    cfg = CalibrationConfig(pixel=AxisCorrection([5.0, 0, 0], [1, 1, 1]),
                            kinematics=AxisCorrection([0, 0, 0], [1, 2.0, 1]))
    texts = calibration_warnings(cfg)
    assert len(texts) == 2
    assert "pixel.offset" in texts[0] and "mm instead of m" in texts[0]
    assert "kinematics.scale" in texts[1]


def test_a_range_no_camera_colour_reaches_is_named_and_a_narrow_real_one_is_not():
    impossible = LabRange("red", (250, 250, 10), (255, 255, 20))  # very light and saturated at once
    grey = LabRange("grey", (128, 128, 128), (128, 128, 128))  # one LAB value, but a real colour's
    (text,) = lab_warnings([impossible, grey], "my/lab_config.yaml")
    assert text.startswith("my/lab_config.yaml: color_range_list.red")
