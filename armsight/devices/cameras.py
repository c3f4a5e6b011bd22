"""Real camera sources: a USB (V4L2) camera, a video file, a folder of images, a single image.

Each implements :class:`~armsight.vision.frame.CameraSource`: ``read()`` returns a BGR :class:`Frame` stamped
with the clock's time (``time.monotonic`` by default, the real world's clock) and carrying the camera info,
or None when a file or folder has no more frames. The camera info comes from a camera_info YAML when one is
given, else it is the simulated camera's (fx = fy = 450, cx = 320, cy = 240 at 640x480); either is scaled
when the images come in another size.

:func:`open_camera` parses the ``--camera`` flag: ``usb:0``, ``usb:/dev/video0``, ``file:PATH`` (a video, an
image folder or one image, which is then repeated).

A USB camera that stops delivering frames (unplugged, driver hiccup) is released and reopened, with a
warning each time, a bounded number of times; then :class:`DeviceError` says it is gone. Nothing waits
forever: opening and reading go through OpenCV's own timeouts.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from armsight.config.camera_info_file import load_camera_info
from armsight.errors import ConfigError, DeviceError
from armsight.geometry.camera_model import CameraModel
from armsight.validate import warn
from armsight.vision.frame import Frame

log = logging.getLogger(__name__)

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
USB_WIDTH, USB_HEIGHT, USB_FOURCC = 640, 480, "MJPG"
OPEN_TIMEOUT_MS = 3000
READ_TIMEOUT_MS = 2000


class CameraSourceBase:
    """What the sources share: camera info for the image size (:attr:`info`), BGR conversion, stamps and
    sequence numbers. Every subclass is a :class:`~armsight.vision.frame.CameraSource`."""

    def __init__(self, name: str, camera_info: CameraModel | None, clock: Callable[[], float]) -> None:
        self.name = name
        self._from_file = camera_info is not None
        self._base_info = camera_info if camera_info is not None else load_camera_info(None)  # the sim camera
        self.info = self._base_info  # for the current image size
        self._clock = clock
        self._seq = 0

    def _info_for(self, width: int, height: int) -> CameraModel:
        if (width, height) != (self.info.width, self.info.height):
            base = self._base_info
            if self._from_file and (width, height) != (base.width, base.height):
                log.warning("camera %s: images are %dx%d but the camera info is for %dx%d; scaling it",
                            self.name, width, height, base.width, base.height)
            self.info = base.scaled(width, height)
        return self.info

    def _frame(self, image: np.ndarray) -> Frame:
        if image.ndim == 2:
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        elif image.shape[2] == 4:
            image = cv2.cvtColor(image, cv2.COLOR_BGRA2BGR)
        h, w = image.shape[:2]
        frame = Frame(image=image, info=self._info_for(w, h), stamp=float(self._clock()), seq=self._seq)
        self._seq += 1
        return frame

    def read(self) -> Frame | None:
        raise NotImplementedError

    def close(self) -> None:
        """Release the device or file (nothing to release for images)."""


def _v4l2_capture(device: int | str) -> Any:
    # OpenCV prints its own WARN lines for a missing device before armsight can say what to do about it;
    # an open that fails is reported by the caller in one line instead.
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
    try:
        cap = cv2.VideoCapture(device, cv2.CAP_V4L2)
    finally:
        cv2.utils.logging.setLogLevel(level)
    if cap.isOpened():
        cap.set(cv2.CAP_PROP_READ_TIMEOUT_MSEC, READ_TIMEOUT_MS)  # honoured where the backend supports it
    return cap


class UsbCamera(CameraSourceBase):
    """A V4L2 camera through OpenCV, asked for MJPG at 640x480. ``device``: an index or a /dev/videoN path.

    When a read fails the camera is released and reopened, up to ``reopen_attempts`` times ``reopen_delay_s``
    apart, each logged as a warning; if it never comes back, :class:`DeviceError`. ``capture_factory`` makes
    the ``cv2.VideoCapture`` (tests pass a fake one)."""

    def __init__(self, device: int | str = 0, *, camera_info: CameraModel | None = None, width: int = USB_WIDTH,
                 height: int = USB_HEIGHT, fourcc: str = USB_FOURCC, reopen_attempts: int = 5,
                 reopen_delay_s: float = 0.5, clock: Callable[[], float] = time.monotonic,
                 capture_factory: Callable[[int | str], Any] = _v4l2_capture,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        super().__init__(f"usb:{device}", camera_info, clock)
        self.device = device
        self.width, self.height, self.fourcc = width, height, fourcc
        self.reopen_attempts = reopen_attempts
        self.reopen_delay_s = reopen_delay_s
        self.reopens = 0  # successful reopenings so far
        self._factory = capture_factory
        self._sleep = sleep
        self._cap = self._open()
        if self._cap is None:
            raise DeviceError(f"camera {self.name} could not be opened; is it plugged in (ls /dev/video*)?")
        self._info_for(int(self._cap.get(cv2.CAP_PROP_FRAME_WIDTH)) or width,
                       int(self._cap.get(cv2.CAP_PROP_FRAME_HEIGHT)) or height)

    def _open(self) -> Any | None:
        try:
            cap = self._factory(self.device)
        except cv2.error as exc:
            log.warning("camera %s: %s", self.name, exc)
            return None
        if cap is None or not cap.isOpened():
            if cap is not None:
                cap.release()
            return None
        cap.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*self.fourcc))
        cap.set(cv2.CAP_PROP_FRAME_WIDTH, self.width)
        cap.set(cv2.CAP_PROP_FRAME_HEIGHT, self.height)
        return cap

    def read(self) -> Frame:
        for attempt in range(self.reopen_attempts + 1):
            if self._cap is not None:
                ok, image = self._cap.read()
                if ok and image is not None and image.size:
                    return self._frame(image)
                log.warning("camera %s stopped delivering frames; reopening it", self.name)
                self._cap.release()
                self._cap = None
            if attempt == self.reopen_attempts:
                break
            self._sleep(self.reopen_delay_s)
            self._cap = self._open()
            if self._cap is not None:
                self.reopens += 1
                log.warning("camera %s reopened (attempt %d of %d)", self.name, attempt + 1, self.reopen_attempts)
            else:
                log.warning("camera %s: reopening failed (attempt %d of %d)", self.name, attempt + 1,
                            self.reopen_attempts)
        raise DeviceError(f"camera {self.name} is gone: no frames and {self.reopen_attempts} reopening attempts "
                          f"{self.reopen_delay_s:g} s apart failed; is it still plugged in?")

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None


class VideoFileSource(CameraSourceBase):
    """The frames of a video file, once; then None."""

    def __init__(self, path: str | Path, *, camera_info: CameraModel | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        super().__init__(f"file:{path}", camera_info, clock)
        self.path = Path(path)
        if not self.path.is_file():
            raise ConfigError("no such video file", key="--camera", value=str(path))
        self._cap = cv2.VideoCapture(str(self.path))
        if not self._cap.isOpened():
            self._cap.release()
            raise ConfigError("not a video OpenCV can read", key="--camera", value=str(path))
        self.fps = float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.frame_count = int(self._cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        w, h = int(self._cap.get(cv2.CAP_PROP_FRAME_WIDTH)), int(self._cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        if w and h:
            self._info_for(w, h)

    def read(self) -> Frame | None:
        if self._cap is None:
            return None
        ok, image = self._cap.read()
        if not ok or image is None:
            return None
        return self._frame(image)

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None


def _imread(path: Path) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if image is None:
        raise ConfigError("not an image OpenCV can read", key="--camera", value=str(path))
    return image


class ImageFolderSource(CameraSourceBase):
    """The images of a folder in name order, once; then None."""

    def __init__(self, path: str | Path, *, camera_info: CameraModel | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        super().__init__(f"file:{path}", camera_info, clock)
        self.path = Path(path)
        self.files = sorted(p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not self.files:
            raise ConfigError(f"no images ({', '.join(IMAGE_SUFFIXES)}) in the folder", key="--camera",
                              value=str(path))
        self._next = 0
        self.skipped: list[Path] = []
        self._first = self._next_image()
        if self._first is None:
            raise ConfigError("no image in the folder OpenCV can read", key="--camera", value=str(path))
        self._info_for(self._first.shape[1], self._first.shape[0])

    def _next_image(self) -> np.ndarray | None:
        """The next readable image; one that is not (truncated, not an image) is skipped with a warning."""
        while self._next < len(self.files):
            path = self.files[self._next]
            self._next += 1
            image = cv2.imread(str(path), cv2.IMREAD_COLOR)
            if image is not None:
                return image
            self.skipped.append(path)
            warn(f"camera {self.name}: skipped {path.name} (not an image OpenCV can read)")
        return None

    def read(self) -> Frame | None:
        image, self._first = (self._first, None) if self._first is not None else (self._next_image(), None)
        if image is None:
            return None
        return self._frame(image)


class ImageSource(CameraSourceBase):
    """One image, delivered again at every read (a copy each time: apps may draw on their frames)."""

    def __init__(self, path: str | Path, *, camera_info: CameraModel | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        super().__init__(f"file:{path}", camera_info, clock)
        self.path = Path(path)
        self._image = _imread(self.path)
        self._info_for(self._image.shape[1], self._image.shape[0])

    def read(self) -> Frame:
        return self._frame(self._image.copy())


def parse_camera_spec(spec: str) -> tuple[str, int | str]:
    """``usb:0`` -> ("usb", 0); ``usb:/dev/video2`` -> ("usb", "/dev/video2"); ``file:PATH`` -> ("file", PATH)."""
    kind, sep, rest = spec.partition(":")
    if not sep or not rest or kind not in ("usb", "file"):
        raise ConfigError("unknown camera; use usb:0, usb:/dev/video0 or file:PATH", key="--camera", value=spec)
    if kind == "usb":
        if rest.isdigit():
            return "usb", int(rest)
        if not rest.startswith("/dev/"):
            raise ConfigError("a USB camera is an index or a /dev/video path", key="--camera", value=spec)
    return kind, rest


def open_camera(spec: str, camera_info_path: str | None = None, *,
                clock: Callable[[], float] = time.monotonic) -> CameraSourceBase:
    """The camera source the ``--camera`` flag names, with the camera info of ``--camera-info`` (if any)."""
    kind, where = parse_camera_spec(spec)
    info = load_camera_info(camera_info_path) if camera_info_path else None
    if kind == "usb":
        return UsbCamera(where, camera_info=info, clock=clock)
    path = Path(where)
    if path.is_dir():
        return ImageFolderSource(path, camera_info=info, clock=clock)
    if not path.exists():
        raise ConfigError("no such file or folder", key="--camera", value=spec)
    if path.suffix.lower() in IMAGE_SUFFIXES:
        return ImageSource(path, camera_info=info, clock=clock)
    return VideoFileSource(path, camera_info=info, clock=clock)
