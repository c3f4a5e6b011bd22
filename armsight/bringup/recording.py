"""What a run leaves behind: the course's windows as PNGs, a side-by-side video, JSON lines."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from armsight.bringup.ending import write_atomic
from armsight.errors import ArmsightError, signals_deferred
from armsight.graph import Graph, Node, qos_profile_latest_image
from armsight.graph.messages import Image, image_array


class WindowSink(Node):
    """A client of an app's window topics (``App.window_topics``): the latest image of each, and how many
    times each was updated. ``--out`` writes its images as PNGs, ``--video`` takes the video window from it."""

    def __init__(self, graph: Graph, topics: dict[str, str], name: str = "window_sink") -> None:
        super().__init__(graph, name)
        self.latest: dict[str, np.ndarray] = {}
        self.updates: dict[str, int] = {}
        self._listeners: dict[str, list[Callable[[float], None]]] = {}
        for window, topic in topics.items():
            self.create_subscription(Image, topic, self._keeper(window), qos_profile_latest_image)

    def add_update_listener(self, window: str, fn: Callable[[float], None]) -> None:
        """Called with the image's stamp (seconds) each time ``window`` is updated, once it is kept."""
        self._listeners.setdefault(window, []).append(fn)

    def _keeper(self, window: str) -> Callable[[Image], None]:
        def keep(msg: Image) -> None:
            self.latest[window] = image_array(msg)
            self.updates[window] = self.updates.get(window, 0) + 1
            for fn in self._listeners.get(window, ()):
                fn(msg.header.stamp_s)

        return keep


def as_bgr(image: np.ndarray) -> np.ndarray:
    if image.ndim == 2:
        return cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    return image


def write_windows(out_dir: Path, windows: dict[str, np.ndarray]) -> list[Path]:
    """One ``<window>.png`` per window the course shows (``BGR.png``, ``result_image.png`` ...), each written
    whole or not at all."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, image in windows.items():
        path = out_dir / f"{name}.png"
        ok, png = cv2.imencode(".png", image)
        if not ok:
            raise ArmsightError(f"could not write {path}")
        written.append(write_atomic(path, png.tobytes()))
    return written


def side_by_side(panels: list[np.ndarray], height: int = 480) -> np.ndarray:
    """Panels scaled to one height and put next to each other."""
    scaled = []
    for p in panels:
        p = as_bgr(p)
        if p.shape[0] != height:
            w = int(round(p.shape[1] * height / p.shape[0]))
            p = cv2.resize(p, (w, height), interpolation=cv2.INTER_AREA)
        scaled.append(p)
    return np.hstack(scaled)


class VideoRecorder:
    """mp4v video of ``left()`` (the wrist view with detections) beside ``right()`` (the overview camera,
    under the simulator), one frame every ``1/fps`` seconds of the run's clock.

    It is written under a temporary name in the same folder and renamed to ``path`` by :meth:`close` (which
    also writes the index an mp4 needs at its end): ``path`` is always a whole, playable video."""

    def __init__(self, path: Path, fps: float, left: Callable[[], np.ndarray | None],
                 right: Callable[[], np.ndarray | None] | None = None) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fps = fps
        self.left = left
        self.right = right
        self.frames = 0
        self._writer: cv2.VideoWriter | None = None
        self._next_t: float | None = None

    def maybe_add(self, t: float) -> None:
        if self._next_t is not None and t + 1e-9 < self._next_t:
            return
        self._next_t = t + 1.0 / self.fps if self._next_t is None else self._next_t + 1.0 / self.fps
        left = self.left()
        if left is None:
            return
        panels = [left]
        if self.right is not None:
            right = self.right()
            if right is not None:
                panels.append(right)
        self.add(side_by_side(panels))

    def add(self, frame: np.ndarray) -> None:
        if self._writer is None:
            h, w = frame.shape[:2]
            # The extension tells OpenCV the container: the temporary name keeps it.
            self._tmp = self.path.with_name(f".{self.path.stem}.{os.getpid()}.partial{self.path.suffix}")
            self._writer = cv2.VideoWriter(str(self._tmp), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (w, h))
            if not self._writer.isOpened():
                raise ArmsightError(f"could not open video {self.path} for writing")
            self._size = (w, h)
        if (frame.shape[1], frame.shape[0]) != self._size:
            frame = cv2.resize(frame, self._size)
        with signals_deferred():  # a frame in the file is a frame counted
            self._writer.write(frame)
            self.frames += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
            os.replace(self._tmp, self.path)
