"""path_planning: move the tool to --target X,Y,Z,PITCH: the base turns first, then the arm, then it lowers.

The target and the point above it are both solved before anything moves; an unreachable target (out of reach,
joint limits, or an arm pose that would hit the table, its base or itself) is refused with a one-line error
and the arm stays where it is. The summary's ``pitch_used`` is the pitch the search found.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass
from typing import Any

from armsight.apps import flags
from armsight.apps.base import App, AppContext, AppSpec
from armsight.errors import ConfigError, UnreachableError
from armsight.graph import Graph
from armsight.robot.pose_target import set_pose_target

APPROACH_HEIGHT = 0.03  # the arm arrives this far above the target, then lowers


@dataclass(frozen=True)
class Settings:
    target: tuple[float, float, float, float] = flags.flag(
        (0.16, 0.0, 0.05, 80.0), "X,Y,Z,PITCH: tool point (metres, world frame) and pitch (degrees, 90 = down)",
        parse=lambda text: flags.floats(text, 4, "--target"))
    approach: float = flags.flag(APPROACH_HEIGHT, "height above the target to arrive at before lowering (metres)",
                                 check=flags.at_least(0.0, "must not be negative"))

    @property
    def position(self) -> tuple[float, float, float]:
        x, y, z, _ = self.target
        return x, y, z

    @property
    def pitch(self) -> float:
        return self.target[3]

    def resolve(self, ctx: flags.FlagContext) -> Settings:
        # Refused here, before the world opens: checked from the home pose, where the app starts.
        poses = ctx.profile.poses
        lo, hi = sorted(poses.pitch_range_deg)
        if not lo <= self.pitch <= hi:
            # Refused rather than searched from the nearest bound: the run would report a pitch it never used.
            raise ConfigError(f"the pitch must be within the profile's {lo:g}..{hi:g} degrees", key="--target",
                              value=",".join(f"{v:g}" for v in self.target))
        x, y, z = self.position
        for label, p in (("target", self.position), ("approach point", (x, y, z + self.approach))):
            res = set_pose_target(p, self.pitch, poses.pitch_range_deg, 1.0, current_pulses=list(poses.home),
                                  profile=ctx.profile)
            if not res.reachable:
                raise UnreachableError(f"--target {','.join(f'{v:g}' for v in self.target)}: the {label} "
                                       f"{tuple(round(v, 4) for v in p)} is unreachable ({res.reason}); nothing moved")
        return self


class PathPlanning(App):
    video_window = None

    def __init__(self, graph: Graph, ctx: AppContext, s: Settings) -> None:
        super().__init__(graph, ctx, "path_planning")
        self.s = s
        self.reached: list[int] | None = None
        self.steps: list[str] = []
        self.pitch_used: float | None = None

    def start(self) -> None:
        self.create_task(self._run(), "plan")

    def _run(self) -> Generator[Any, None, None]:
        poses = self.profile.poses
        yield from self.go_to(poses.home, 1.0, gripper=self.profile.gripper.open_pulse, settle=0.1)
        x, y, z = self.s.position
        above = yield self.solve_async((x, y, z + self.s.approach), self.s.pitch)
        final = yield self.solve_async((x, y, z), self.s.pitch)
        if not (above.success and final.success):
            why = above.message if not above.success else final.message
            self.report(f"target {self.s.position} unreachable ({why}); not moving", reachable=False, reason=why)
            self.finish("unreachable")
            return
        current = self.arm_pulses() or list(poses.home)
        base_id = self.profile.arm_servo_ids[0]
        # 1. the base alone
        d = self.move_duration([above.pulses[0], *current[1:]])
        self.move_servos(d, [(base_id, above.pulses[0])])
        self.steps.append("base")
        self.report(f"base -> {above.pulses[0]}", step="base", pulses=[above.pulses[0]])
        yield d + 0.1
        # 2. the arm, to the point above the target
        d = self.move_duration(above.pulses)
        yield from self.go_to(above.pulses, d, settle=0.1)
        self.steps.append("arm")
        self.report(f"arm -> {above.pulses} (above the target, pitch {above.pitch:.0f})", step="arm",
                    pulses=above.pulses, pitch=above.pitch)
        # 3. lower
        d = self.move_duration(final.pulses, minimum=0.5)
        yield from self.go_to(final.pulses, d, settle=0.2)
        self.steps.append("lower")
        self.reached = self.arm_pulses()
        self.pitch_used = final.pitch
        self.report(f"lowered to {self.s.position} at pitch {final.pitch:.0f}: pulses {final.pulses}",
                    step="lower", pulses=final.pulses, pitch=final.pitch, position=list(self.s.position))
        self.finish("done")

    def summary(self) -> dict[str, Any]:
        # "pitch" is the one asked for; the search may settle on another (the asked one unreachable or
        # colliding), and "pitch_used" says which.
        return {"app": "path_planning", "target": list(self.s.position), "pitch": self.s.pitch,
                "pitch_used": self.pitch_used, "steps": self.steps, "reached_pulses": self.reached}


SPEC = AppSpec(name="path_planning", summary=__doc__.splitlines()[0],
               create=lambda g, ctx, s: PathPlanning(g, ctx, s), settings_type=Settings,
               default_duration=8.0)
