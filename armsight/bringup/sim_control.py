"""The simulator's controls for a person watching a run (the dashboard): pause and resume, a new scene from
another seed, and the moving target's path.

Every method runs in the executor's thread (the dashboard sends them through the graph's thread-safe entry),
so the workcell is only ever touched from the thread that steps it. While paused, :meth:`advance` holds the
clock and keeps serving the graph's thread-safe calls (the dashboard's snapshots, a service call, ``resume``)
at the same simulated instant; no timer fires and no task wakes that would not at that instant anyway.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from armsight.errors import ConfigError

PAUSE_POLL_S = 0.02  # wall seconds between looks at the graph's thread-safe calls while paused
PATH_SAMPLES = 120  # points of the moving target's path sent to the page (one lap)


class SimControl:
    """Bound to one run: its world (with ``world.sim``, the Workcell), the graph it spins and, for a tracking
    app, the carrier's driver (:func:`armsight.bringup.moving_target.drive_carrier`)."""

    def __init__(self, world: Any, graph: Any, driver: Any = None, app: Any = None) -> None:
        if world.sim is None:
            raise ConfigError("only the simulator can be paused or given a new scene", key="--robot",
                              value="not sim")
        self.world = world
        self.graph = graph
        self.driver = driver
        self.app = app
        self.paused = False
        self.seed = int(world.sim.scenario.seed)
        self.scenes = 0  # new scenes laid out so far

    # ---------------------------------------------------------------- time

    def advance(self, step: Callable[[float], None]) -> Callable[[float], None]:
        """``step`` (the clock's advance, paced or not) held while paused."""
        def advance(seconds: float) -> None:
            while self.paused and self.graph.ok():
                self.graph.executor.spin_once(now=self.world.clock.now())
                time.sleep(PAUSE_POLL_S)
            if self.graph.ok():
                step(seconds)

        return advance

    def pause(self, paused: bool = True) -> dict[str, Any]:
        self.paused = bool(paused)
        return self.status()

    # ---------------------------------------------------------------- the scene

    def new_scene(self, seed: int) -> dict[str, Any]:
        """The blocks laid out as ``seed``'s scene would have them (same blocks, new places and yaws); the app
        hears of it through its ``scene_reset`` when it has one (a sorting app forgets its stacks)."""
        from armsight.sim.scenario import layout_blocks

        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
            raise ConfigError("a seed is an integer in 0..2^32-1", key="seed", value=seed)
        cell = self.world.sim
        current = list(cell.placements)
        fresh = layout_blocks(replace(cell.scenario, seed=seed))
        if sorted(p.label for p in fresh) != sorted(p.label for p in current):
            raise ConfigError("that seed's scene holds other blocks than this run's", key="seed", value=seed)
        free = list(current)
        for p in fresh:
            block = next(b for b in free if b.label == p.label)
            free.remove(block)
            cell.place_block(block.name, p.position, p.yaw_deg)
        if self.driver is not None and self.driver.path.spec.kind == "random_walk":
            from armsight.sim.moving_target import CarrierPath

            self.driver.path = CarrierPath(replace(self.driver.path.spec, seed=seed))  # the walk is the seed's too
        self.seed = seed
        self.scenes += 1
        reset = getattr(self.app, "scene_reset", None)
        if callable(reset):
            reset()
        return self.status()

    def set_path(self, kind: str | None = None, speed: float | None = None, radius: float | None = None
                 ) -> dict[str, Any]:
        """The moving target's path from now on (what is not given stays); its clock restarts."""
        from armsight.sim.moving_target import PATH_KINDS, CarrierPath

        if self.driver is None:
            raise ConfigError("this run has no moving target", key="path", value=kind)
        spec = self.driver.path.spec
        if kind is not None and kind not in (*PATH_KINDS, "still"):
            raise ConfigError(f"unknown path; use one of {', '.join((*PATH_KINDS, 'still'))}", key="path",
                              value=kind)
        for key, v in (("speed", speed), ("radius", radius)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v)
                                  or v < 0 or (key == "radius" and not 0 < v <= 0.2)):
                raise ConfigError("speed is >= 0 m/s; radius is in (0, 0.2] m", key=key, value=v)
        new = replace(spec, kind=spec.kind if kind in (None, "still") else kind,
                      speed=0.0 if kind == "still" else (spec.speed if speed is None else float(speed)),
                      size=spec.size if radius is None else float(radius))
        self.driver.path = CarrierPath(new)
        if self.driver.t0 is not None:
            self.driver.start(self.world.clock.now())
        return self.status()

    # ---------------------------------------------------------------- what the page shows

    def status(self) -> dict[str, Any]:
        out: dict[str, Any] = {"paused": self.paused, "seed": self.seed, "scenes": self.scenes,
                               "t": round(float(self.world.clock.now()), 3)}
        if self.driver is not None:
            spec = self.driver.path.spec
            axes = (0, 1) if spec.plane == "table" else (1, 2)
            last = self.driver.last
            out["path"] = {"kind": "still" if spec.speed == 0 else spec.kind, "speed": spec.speed,
                           "radius": spec.size, "plane": spec.plane, "points": self._lap(axes),
                           "target": None if last is None else [round(float(last.position[i]), 4) for i in axes]}
        return out

    def _lap(self, axes: tuple[int, int]) -> list[list[float]]:
        """The path's points over one lap (a random walk: its first metre), in the plane's two axes, metres."""
        spec = self.driver.path.spec
        return [[round(spec.centre[axes[0]] + float(a), 4), round(spec.centre[axes[1]] + float(b), 4)]
                for a, b in self.driver.path.lap(PATH_SAMPLES)]
