"""``eval sorting|localization --realism LEVEL --calibrate``: the calibration workflow first, then the score,
and a score after every stage.

Each scene's seed draws its own arm (servo offsets, links, camera mount, camera); the workflow
(:mod:`armsight.calibration.workflow`) runs on that arm in its own scenes (chessboard, tag, block layouts) and
leaves a --config-dir. The colours are learnt once per level (they depend on the rooms, not the arm).

Per stage (``uncalibrated`` = the shipped files, then after ``intrinsics``, ``servos``, ``extrinsics``,
``offsets``, ``colors``), at the observation pose of the scene being scored, the apps' detector runs with
that stage's files: ``blocks`` found (matched to a true block of the same label within the gate), ``missed``,
``extra``, and the horizontal error of each found block's centre (``median_err_mm``, ``p95_err_mm``).
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from armsight.calibration.workflow import STAGES, Stage, learn_colors, observe_blocks, run_workflow
from armsight.robot.profile import RobotProfile

GATE_M = 0.02


class StageTally:
    """Detection and localisation figures of one stage over every scene scored."""

    def __init__(self) -> None:
        self.errors: list[float] = []
        self.missed = 0
        self.extra = 0
        self.summaries: list[dict[str, Any]] = []

    def add(self, found: list[tuple[str, np.ndarray]], truth: list[Any], gate: float = GATE_M) -> None:
        from armsight.calibration.offsets import match_nearest

        for label in {b.label for b in truth} | {lab for lab, _ in found}:
            t = np.array([b.position for b in truth if b.label == label]).reshape(-1, 3)
            m = np.array([p for lab, p in found if lab == label]).reshape(-1, 3)
            pairs = match_nearest(m, t, gate)
            self.missed += len(t) - len(pairs)
            self.extra += len(m) - len(pairs)
            self.errors += [float(np.linalg.norm(m[i, :2] - t[j, :2])) for i, j in pairs]

    def as_dict(self) -> dict[str, Any]:
        e = np.asarray(self.errors, dtype=float) * 1000
        out: dict[str, Any] = {"blocks": len(e), "missed": self.missed, "extra": self.extra,
                               "median_err_mm": round(float(np.median(e)), 3) if len(e) else None,
                               "p95_err_mm": round(float(np.percentile(e, 95)), 3) if len(e) else None}
        out.update(_merge(self.summaries))
        return out


def _merge(summaries: list[dict[str, Any]]) -> dict[str, Any]:
    """The stage's own figures over the arms: the median of each number found in every summary."""
    if not summaries:
        return {}
    out: dict[str, Any] = {}
    flags: dict[str, list[bool]] = {}

    def walk(prefix: str, d: dict[str, Any]) -> None:
        for k, v in d.items():
            if isinstance(v, dict):
                walk(f"{prefix}{k}.", v)
            elif isinstance(v, bool):  # a yes/no per arm (the offsets applied): the fraction of arms saying yes
                flags.setdefault(f"{prefix}{k}", []).append(v)
            elif isinstance(v, int | float):
                out.setdefault(f"{prefix}{k}", []).append(float(v))

    for s in summaries:
        walk("", s)
    merged = {f"calibration_{k}_median": round(float(np.median(v)), 4) for k, v in out.items()
              if len(v) == len(summaries) and "abs_error_pulses." not in k}
    merged.update({f"calibration_{k}_fraction": round(sum(v) / len(summaries), 4) for k, v in flags.items()})
    return merged


class CalibratedArms:
    """The workflow per arm (scene seed) at one level, its files in a temporary folder."""

    def __init__(self, profile: RobotProfile, level: str, root: Path | None = None) -> None:
        self.profile = profile
        self.level = level
        self._tmp = None if root is not None else tempfile.TemporaryDirectory(prefix="armsight-calibrate-")
        self.root = Path(root) if root is not None else Path(self._tmp.name)
        self.tallies = {name: StageTally() for name in STAGES}
        self._colors: Path | None = None
        self.last_stages: list[Stage] = []

    def colors(self) -> Path:
        if self._colors is None:
            self._colors = self.root / "lab_config.yaml"
            learn_colors(self.profile, self.level, self._colors)
        return self._colors

    def calibrate(self, arm_seed: int) -> list[Stage]:
        stages = run_workflow(self.profile, self.level, arm_seed, self.root / f"arm{arm_seed}", colors=self.colors())
        for s in stages:
            if s.summary:
                self.tallies[s.name].summaries.append(s.summary)
        self.last_stages = stages
        return stages

    def score_stages(self, stages: list[Stage], scenario: Any, gate: float = GATE_M) -> None:
        """Each stage's detection and localisation at the observation pose of ``scenario``."""
        for s in stages:
            found, truth = observe_blocks(self.profile, scenario, s.files)
            self.tallies[s.name].add(found, truth, gate)

    def stages_dict(self) -> dict[str, Any]:
        return {name: t.as_dict() for name, t in self.tallies.items()}

    def close(self) -> None:
        if self._tmp is not None:
            self._tmp.cleanup()


def sorting_failures(scene: Any, initial: list[Any]) -> dict[str, Any]:
    """Where one sorted scene's failures come from: ``missed`` (blocks the app never took up), ``grasps_failed``
    (given up after slipping or a blocked descent), ``unreachable``, ``placed_off`` (placed, but not resting
    inside the place square), and the app's localisation error (its pick position against the block's true
    start, horizontal, mm)."""
    results = [e for e in scene.events if "result" in e]
    placed = [e for e in results if e["result"] == "placed"]
    skipped = [e for e in results if e["result"] == "skipped"]
    failed = [e for e in skipped if str(e.get("reason", "")).startswith(("slipped", "blocked"))]
    errs = []
    for e in placed:
        start = [np.asarray(b.position, float) for b in initial if b.label == e["label"]]
        if start and "from" in e:
            errs.append(min(float(np.linalg.norm(np.asarray(e["from"][:2]) - s[:2])) for s in start) * 1000)
    return {"missed": max(0, scene.blocks - len(placed) - len(skipped)), "grasps_failed": len(failed),
            "unreachable": len(skipped) - len(failed), "placed_off": max(0, len(placed) - scene.placed_correctly),
            "pick_err_mm": errs}
