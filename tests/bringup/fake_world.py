"""A world without physics for the graph and bringup tests: a manual clock, a bus that ramps linearly,
a camera that returns a fixed image (or a few, then ends)."""

from __future__ import annotations

import numpy as np

from armsight.bringup.world import World
from armsight.geometry.camera_model import CameraModel
from armsight.graph import ManualClock
from armsight.robot.profile_registry import get_profile
from armsight.vision.frame import Frame

JETARM = get_profile("jetarm")


class RampBus:
    def __init__(self, clock: ManualClock, start: dict[int, int] | None = None) -> None:
        self.clock = clock
        self.pos = {i: 500 for i in (1, 2, 3, 4, 5)} | {10: 200}
        self.pos.update(start or {})
        self.ramps: dict[int, tuple[float, float, float, float]] = {}
        self.log: list[tuple[float, float, list[tuple[int, int]]]] = []

    def _now_pos(self, i: int) -> float:
        if i not in self.ramps:
            return float(self.pos[i])
        t0, p0, t1, p1 = self.ramps[i]
        t = self.clock.now()
        if t >= t1:
            return p1
        return p0 + (p1 - p0) * (t - t0) / (t1 - t0)

    def move(self, duration_s, targets):
        t = self.clock.now()
        self.log.append((t, duration_s, list(targets)))
        for i, p in targets:
            self.ramps[i] = (t, self._now_pos(i), t + max(duration_s, 1e-6), float(p))

    def read_positions(self, ids):
        return {i: int(round(self._now_pos(i))) for i in ids}

    def stop(self):
        for i in list(self.ramps):
            self.pos[i] = int(round(self._now_pos(i)))
            del self.ramps[i]


INFO = CameraModel.pinhole(450.0, 450.0, 320.0, 240.0, 640, 480)


class StillCamera:
    def __init__(self, clock, image: np.ndarray, count: int | None = None) -> None:
        self.clock = clock
        self.image = image
        self.count = count
        self.reads = 0

    def read(self):
        if self.count is not None and self.reads >= self.count:
            return None
        self.reads += 1
        return Frame(self.image, INFO, self.clock.now(), self.reads)

    def close(self):
        pass


def test_image() -> np.ndarray:
    img = np.full((480, 640, 3), 200, np.uint8)
    img[200:260, 300:360] = (0, 0, 220)  # a red square, BGR
    return img


test_image.__test__ = False  # not a test: a helper


def fake_world(image: np.ndarray | None = None, frames: int | None = None, arm: bool = True) -> World:
    clock = ManualClock()
    bus = RampBus(clock) if arm else None
    cam = StillCamera(clock, test_image() if image is None else image, frames)
    return World(bus=bus, camera=cam, clock=clock, camera_info=INFO, is_sim=False, profile=JETARM)
