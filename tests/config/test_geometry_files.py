"""transform.yaml, calibration.yaml and camera_info YAML: round trips and bad files."""

import numpy as np
import pytest
import yaml

from armsight.config.calibration_file import (
    AxisCorrection,
    CalibrationConfig,
    read_calibration,
    write_calibration,
)
from armsight.config.camera_info_file import read_camera_info_file, write_camera_info_file
from armsight.config.transform_file import read_hand_camera, read_transform, write_transform
from armsight.errors import ConfigError

# A transform.yaml as the vendor's calibration writes it (yaml.dump, block style, sorted keys),
# with a key we do not know that must survive.
VENDOR_TRANSFORM = """\
corners:
- - 0.065
  - 0.0835
  - 0.0
- - -0.065
  - 0.0835
  - 0.0
- - -0.065
  - -0.0835
  - 0.0
- - 0.065
  - -0.0835
  - 0.0
- - 0.0
  - 0.0
  - 0.0
extristric:
- - 5.0e-05
  - 0.026
  - 0.2308
- - 0.0174524064372835
  - 0.9998476951563913
  - 0.0
- - 0.9924860661112483
  - -0.017323866546476547
  - -0.12186934340514748
- - -0.12185078250262198
  - 0.0021269434009622645
  - -0.992546151641322
plane:
- 0.0012
- -0.1214
- -0.9926
- 0.2301
white_area_pose_cam:
- [1.0, 0.0, 0.0, 0.0]
- [0.0, 1.0, 0.0, 0.026]
- [0.0, 0.0, 1.0, 0.2308]
- [0.0, 0.0, 0.0, 1.0]
white_area_pose_world:
- [1.0, 0.0, 0.0, 0.1655]
- [0.0, 1.0, 0.0, 0.009]
- [0.0, 0.0, 1.0, -0.0033]
- [0.0, 0.0, 0.0, 1.0]
white_area_world_size:
  height: 0.135
  width: 0.175
"""

VENDOR_CALIBRATION = """\
depth:
  offset: [0.0, 0.0, 0.0]
  scale: [1.0, 1.0, 1.0]
kinematics:
  offset: [0.003, 0.006, 0.0]
  scale: [1.0, 1.05, 1.0]
pixel:
  offset: [0.009, -0.006, 0.0]
  scale: [1.0, 0.97, 1.0]
"""

ROS_CAMERA_INFO = """\
image_width: 640
image_height: 480
camera_name: usb_cam
camera_matrix:
  rows: 3
  cols: 3
  data: [521.889, 0, 339.687, 0, 525.09, 240.343, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.471447, 0.179323, 0.005322, -0.008937, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [400.1, 0, 345.2, 0, 0, 450.3, 238.9, 0, 0, 0, 1, 0]
"""


def _round_trip(tmp_path, text, read, write):
    src = tmp_path / "in.yaml"
    src.write_text(text)
    cfg = read(src)
    out = tmp_path / "out.yaml"
    write(out, cfg)
    assert yaml.safe_load(out.read_text()) == yaml.safe_load(text)  # the same content
    again = tmp_path / "again.yaml"
    write(again, read(out))
    assert again.read_text() == out.read_text()  # and our own writing is a fixed point
    return cfg


def test_transform_round_trip_keeps_everything(tmp_path):
    cfg = _round_trip(tmp_path, VENDOR_TRANSFORM, read_transform, write_transform)
    assert cfg.tag_t_cam == pytest.approx([5e-05, 0.026, 0.2308])
    assert cfg.corners.shape == (5, 3) and cfg.plane is not None and cfg.plane.shape == (4,)
    assert cfg.extra == {"white_area_world_size": {"height": 0.135, "width": 0.175}}
    assert np.allclose(cfg.T_cam_tag[:3, :3], cfg.tag_R_cam)


def test_calibration_round_trip_and_apply(tmp_path):
    cfg = _round_trip(tmp_path, VENDOR_CALIBRATION, read_calibration, write_calibration)
    assert cfg.pixel.apply([0.1, 0.2, 0.03]) == pytest.approx([0.109, 0.2 * 0.97 - 0.006, 0.03])
    assert cfg.kinematics.invert(cfg.kinematics.apply([0.1, -0.05, 0.01])) == pytest.approx([0.1, -0.05, 0.01])
    assert read_calibration().pixel.is_identity  # the shipped file changes nothing


def test_camera_info_round_trip(tmp_path):
    f = _round_trip(tmp_path, ROS_CAMERA_INFO, read_camera_info_file, write_camera_info_file)
    assert f.camera_name == "usb_cam" and f.info.D[0] == pytest.approx(-0.471447)
    assert f.P is not None and f.P[0, 0] == pytest.approx(400.1)
    sim = read_camera_info_file().info
    assert (sim.fx, sim.fy, sim.cx, sim.cy, sim.width, sim.height) == (450, 450, 320, 240, 640, 480)


def test_written_defaults_round_trip(tmp_path):
    for read, write in ((read_transform, write_transform), (read_calibration, write_calibration),
                        (read_camera_info_file, write_camera_info_file)):
        cfg = read(None)
        write(tmp_path / "x.yaml", cfg)
        src = cfg.source
        assert yaml.safe_load((tmp_path / "x.yaml").read_text()) == yaml.safe_load(open(src).read())


def _edit(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


BAD_TRANSFORMS = [
    (_edit(VENDOR_TRANSFORM, "extristric:", "extrinsic:"), "extristric", "missing key"),
    (_edit(VENDOR_TRANSFORM, "- - 5.0e-05\n  - 0.026\n  - 0.2308\n", ""), "extristric", "4x3"),
    (_edit(VENDOR_TRANSFORM, "- - 0.0174524064372835\n  - 0.9998476951563913",
           "- - 0.5\n  - 0.9998476951563913"), "extristric", "not a rotation"),
    (_edit(VENDOR_TRANSFORM, "- [0.0, 0.0, 1.0, -0.0033]", "- [0.0, 0.0, 2.0, -0.0033]"),
     "white_area_pose_world", "not a rotation"),
    (_edit(VENDOR_TRANSFORM, "- [0.0, 0.0, 0.0, 1.0]\nwhite_area_pose_world", "- [0.0, 0.0, 1.0, 1.0]\n"
           "white_area_pose_world"), "white_area_pose_cam", "last row"),
    (_edit(VENDOR_TRANSFORM, "- 0.2301\n", ""), "plane", "4 numbers"),
    (_edit(VENDOR_TRANSFORM, "  - 0.0835\n  - 0.0\n- - -0.065", "  - 0.0835\n- - -0.065"), "corners", "Nx3"),
    (_edit(VENDOR_TRANSFORM, "- [1.0, 0.0, 0.0, 0.1655]", "- [1.0, 0.0, 0.0, abc]"), "white_area_pose_world",
     "matrix"),
]


@pytest.mark.parametrize("text,key,what", BAD_TRANSFORMS)
def test_bad_transform_names_file_and_key(tmp_path, text, key, what):
    p = tmp_path / "transform.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as e:
        read_transform(p)
    assert e.value.file == str(p) and e.value.key == key
    assert str(p) in str(e.value) and key in str(e.value) and what in str(e.value)


BAD_CALIBRATIONS = [
    (_edit(VENDOR_CALIBRATION, "pixel:", "pixels:"), "pixel", "missing key"),
    (_edit(VENDOR_CALIBRATION, "  offset: [0.009, -0.006, 0.0]\n", ""), "pixel.offset", "missing key"),
    (_edit(VENDOR_CALIBRATION, "scale: [1.0, 1.05, 1.0]", "scale: [1.0, 1.05]"), "kinematics.scale",
     "3 numbers"),
    (_edit(VENDOR_CALIBRATION, "scale: [1.0, 0.97, 1.0]", "scale: [1.0, 0.0, 1.0]"), "pixel.scale", "collapses"),
    (_edit(VENDOR_CALIBRATION, "depth:\n  offset: [0.0, 0.0, 0.0]\n  scale: [1.0, 1.0, 1.0]\n", "depth: 3\n"),
     "depth", "mapping"),
]


@pytest.mark.parametrize("text,key,what", BAD_CALIBRATIONS)
def test_bad_calibration_names_file_and_key(tmp_path, text, key, what):
    p = tmp_path / "calibration.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as e:
        read_calibration(p)
    assert e.value.file == str(p) and e.value.key == key and what in str(e.value)


BAD_CAMERA_INFOS = [
    (_edit(ROS_CAMERA_INFO, "image_width: 640\n", ""), "image_width"),
    (_edit(ROS_CAMERA_INFO, "data: [521.889, 0, 339.687, 0, 525.09, 240.343, 0, 0, 1]",
           "data: [521.889, 0, 339.687, 0, 525.09, 240.343]"), "camera_matrix.data"),
    (_edit(ROS_CAMERA_INFO, "  rows: 1\n  cols: 5\n  data: [-0.471447, 0.179323, 0.005322, -0.008937, 0]",
           "  rows: 1\n  cols: 3\n  data: [-0.471447, 0.179323, 0.005322]"), "distortion_coefficients"),
    (_edit(ROS_CAMERA_INFO, "plumb_bob", "fisheye"), "distortion_model"),
]


@pytest.mark.parametrize("text,key", BAD_CAMERA_INFOS)
def test_bad_camera_info_names_file_and_key(tmp_path, text, key):
    p = tmp_path / "camera_info.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as e:
        read_camera_info_file(p)
    assert e.value.file == str(p) and e.value.key == key


def test_unreadable_and_not_yaml(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        read_transform(tmp_path / "nope.yaml")
    p = tmp_path / "t.yaml"
    p.write_text("extristric: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        read_transform(p)
    p.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping at the top level"):
        read_calibration(p)


def test_hand_camera_key(tmp_path):
    assert read_hand_camera(read_transform().source)[0, 2] == 1.0
    p = tmp_path / "h.yaml"
    p.write_text("residuals: {}\n")
    with pytest.raises(ConfigError) as e:
        read_hand_camera(p)
    assert e.value.key == "hand2cam_tf_matrix"


def test_correction_validates_shape():
    c = AxisCorrection([1, 2, 3], [1, 1, 1])
    assert c.apply(np.zeros((2, 3))) == pytest.approx(np.array([[1, 2, 3], [1, 2, 3]]))
    assert CalibrationConfig().to_document()["pixel"] == {"offset": [0.0, 0.0, 0.0], "scale": [1.0, 1.0, 1.0]}
