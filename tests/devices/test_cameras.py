"""Camera sources from files, and the USB camera's reopening, with a fake capture device."""

import logging

import cv2
import numpy as np
import pytest

from armsight.devices.cameras import (
    ImageFolderSource,
    ImageSource,
    UsbCamera,
    VideoFileSource,
    open_camera,
    parse_camera_spec,
)
from armsight.errors import ConfigError, DeviceError
from armsight.vision.frame import CameraSource


class Ticks:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        self.t += 0.5
        return self.t


def _image(w, h, value):
    img = np.zeros((h, w, 3), np.uint8)
    img[:] = (value, 255 - value, 7)
    return img


def test_an_image_is_repeated_with_the_sim_intrinsics_scaled(tmp_path):
    path = tmp_path / "one.png"
    cv2.imwrite(str(path), _image(320, 240, 40))
    src = open_camera(f"file:{path}", clock=Ticks())
    assert isinstance(src, ImageSource) and isinstance(src, CameraSource)
    frames = [src.read() for _ in range(3)]
    assert [f.seq for f in frames] == [0, 1, 2]
    assert [f.stamp for f in frames] == [0.5, 1.0, 1.5]
    info = frames[0].info
    assert (info.width, info.height) == (320, 240)
    assert (info.fx, info.fy, info.cx, info.cy) == (225.0, 225.0, 160.0, 120.0)
    frames[0].image[:] = 0  # an app drawing on its frame does not change the next one
    assert frames[1].image[0, 0].tolist() == [40, 215, 7]
    assert src.read().image[0, 0].tolist() == [40, 215, 7]


def test_an_image_folder_in_name_order_then_the_end(tmp_path):
    for name, v in (("b.png", 20), ("a.png", 10), ("c.jpg", 30)):
        cv2.imwrite(str(tmp_path / name), _image(64, 48, v))
    cv2.imwrite(str(tmp_path / "d.png"), np.full((48, 64), 99, np.uint8))  # grey becomes BGR
    (tmp_path / "notes.txt").write_text("not an image")
    src = open_camera(f"file:{tmp_path}")
    assert isinstance(src, ImageFolderSource)
    frames = []
    while (f := src.read()) is not None:
        frames.append(f)
    assert [int(f.image[0, 0, 0]) for f in frames[:2]] == [10, 20]
    assert len(frames) == 4 and all(f.image.shape == (48, 64, 3) for f in frames)
    assert frames[3].image[0, 0].tolist() == [99, 99, 99]
    assert src.read() is None


def test_a_video_file_then_the_end(tmp_path):
    path = tmp_path / "v.avi"
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (160, 120))
    for k in range(5):
        out.write(_image(160, 120, 40 * k))
    out.release()
    src = open_camera(f"file:{path}", clock=Ticks())
    assert isinstance(src, VideoFileSource)
    frames = []
    while (f := src.read()) is not None:
        frames.append(f)
    src.close()
    assert len(frames) == 5
    assert frames[0].info.fx == pytest.approx(112.5) and frames[0].info.width == 160
    assert [f.stamp for f in frames] == [0.5, 1.0, 1.5, 2.0, 2.5]
    assert abs(int(frames[3].image[60, 80, 0]) - 120) < 8


def test_camera_info_from_a_yaml_and_scaled_when_the_size_differs(tmp_path, caplog):
    K = np.array([[521.889, 0, 339.687], [0, 525.090, 240.343], [0, 0, 1]])
    D = np.array([-0.471447, 0.179323, 0.005322, -0.008937, 0.0])
    info_path = tmp_path / "usb_cam.yaml"  # as ROS camera_calibration writes it
    info_path.write_text(
        "image_width: 640\nimage_height: 480\ncamera_name: usb_cam\n"
        f"camera_matrix:\n  rows: 3\n  cols: 3\n  data: {K.reshape(-1).tolist()}\n"
        "distortion_model: plumb_bob\n"
        f"distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: {D.tolist()}\n")
    big, small = tmp_path / "big.png", tmp_path / "small.png"
    cv2.imwrite(str(big), _image(640, 480, 1))
    cv2.imwrite(str(small), _image(320, 240, 1))
    info = open_camera(f"file:{big}", str(info_path)).read().info
    assert np.allclose(info.K, K) and np.allclose(info.D, D)
    with caplog.at_level(logging.WARNING, logger="armsight.devices.cameras"):
        info = open_camera(f"file:{small}", str(info_path)).read().info
    assert "images are 320x240 but the camera info is for 640x480" in caplog.text
    assert info.fx == pytest.approx(521.889 / 2) and info.cy == pytest.approx(240.343 / 2)
    assert np.allclose(info.D, D)


def test_camera_specs():
    assert parse_camera_spec("usb:0") == ("usb", 0)
    assert parse_camera_spec("usb:/dev/video2") == ("usb", "/dev/video2")
    assert parse_camera_spec("file:/tmp/x.mp4") == ("file", "/tmp/x.mp4")
    for bad in ("usb:", "cam:0", "usb:front", "0", "file:"):
        with pytest.raises(ConfigError, match="--camera"):
            parse_camera_spec(bad)
    with pytest.raises(ConfigError, match="no such file or folder"):
        open_camera("file:/nonexistent/video.mp4")


class FakeCapture:
    """Delivers ``frames`` frames, then fails every read (the camera was unplugged)."""

    def __init__(self, frames, opened=True, size=(640, 480)):
        self.frames, self.opened, self.size = frames, opened, size
        self.props = {}
        self.released = False

    def isOpened(self):
        return self.opened

    def set(self, prop, value):
        self.props[prop] = value
        return True

    def get(self, prop):
        return {cv2.CAP_PROP_FRAME_WIDTH: self.size[0], cv2.CAP_PROP_FRAME_HEIGHT: self.size[1]}.get(prop, 0)

    def read(self):
        if self.frames <= 0:
            return False, None
        self.frames -= 1
        return True, _image(*self.size, 5)

    def release(self):
        self.released = True


def test_a_usb_camera_asks_for_mjpg_640x480_and_comes_back_after_a_hiccup(caplog):
    devices = [FakeCapture(2), FakeCapture(0, opened=False), FakeCapture(3)]
    opened = []

    def factory(dev):
        opened.append(dev)
        return devices.pop(0)

    sleeps = []
    cam = UsbCamera("/dev/video4", capture_factory=factory, sleep=sleeps.append, reopen_attempts=3)
    first = opened and cam._cap
    assert first.props[cv2.CAP_PROP_FOURCC] == cv2.VideoWriter_fourcc(*"MJPG")
    assert (first.props[cv2.CAP_PROP_FRAME_WIDTH], first.props[cv2.CAP_PROP_FRAME_HEIGHT]) == (640, 480)
    assert cam.info.fx == 450.0
    with caplog.at_level(logging.WARNING, logger="armsight.devices.cameras"):
        frames = [cam.read() for _ in range(5)]
    assert all(f.image.shape == (480, 640, 3) for f in frames)
    assert [f.seq for f in frames] == [0, 1, 2, 3, 4]
    assert opened == ["/dev/video4"] * 3 and first.released
    assert cam.reopens == 1 and len(sleeps) == 2
    assert "camera usb:/dev/video4 stopped delivering frames; reopening it" in caplog.text
    assert "camera usb:/dev/video4 reopened (attempt 2 of 3)" in caplog.text
    cam.close()


def test_a_usb_camera_that_is_gone_raises_after_a_bounded_number_of_attempts():
    made = []

    def factory(dev):
        made.append(dev)
        return FakeCapture(1) if len(made) == 1 else FakeCapture(0, opened=False)

    sleeps = []
    cam = UsbCamera(0, capture_factory=factory, sleep=sleeps.append, reopen_attempts=4, reopen_delay_s=0.25)
    assert cam.read() is not None
    with pytest.raises(DeviceError, match=r"camera usb:0 is gone: no frames and 4 reopening attempts 0.25 s apart"):
        cam.read()
    assert sleeps == [0.25] * 4 and len(made) == 5


def test_a_usb_camera_that_is_not_there_is_a_clear_error():
    with pytest.raises(DeviceError, match=r"camera usb:/dev/video97 could not be opened"):
        open_camera("usb:/dev/video97")
