"""The calibration tag seen from many arm poses: the loop that visits them and the least squares that reads them.

Both ``calibrate hand-eye`` and ``calibrate servos`` move the arm through a list of poses, find the tag's
corners at each, and fit a few numbers (the camera mount, servo zero offsets) to those corners by
Levenberg-Marquardt with a numeric Jacobian; this module holds what they share.

At each pose the arm's position is read several times and averaged: a read is whole pulses with noise on top
and a servo stops anywhere inside its deadband, so one read is worth about half a pulse of error (an eighth of a
degree per joint, a millimetre at the tag), which the mean of several brings down.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from armsight.calibration.extrinsics import DEFAULT_TAG_ID, TagNotFound, grab_frames, move_and_settle, observe_tag
from armsight.geometry.transforms import make_T

READS = 10  # position reads averaged per pose
READ_INTERVAL_S = 0.02


@dataclass
class TagView:
    """One pose's observation: the arm's pulses as read back (servos 1..5, the mean of the reads) and the
    tag's corner pixels (4, 2)."""

    pulses: np.ndarray
    corners: np.ndarray


def read_pulses(world, reads: int = READS) -> np.ndarray:
    """The arm's pulses (servos 1..5), the mean of ``reads`` reads a little apart."""
    ids = list(world.profile.arm_servo_ids)
    out = []
    for _ in range(max(1, reads)):
        r = world.bus.read_positions(ids)
        out.append([r[sid] for sid in ids])
        world.clock.sleep(READ_INTERVAL_S)
    return np.mean(np.asarray(out, dtype=float), axis=0)


def observe_tag_views(world, poses: Sequence[Sequence[int]], tag_id: int = DEFAULT_TAG_ID, frames: int = 3,
                      reads: int = READS) -> tuple[list[TagView], list[list[int]]]:
    """Visit ``poses``, find the tag's corners at each (a pose where it is not seen is skipped), then go back to
    the observation pose. Returns the views and the pulses read back at each pose used (whole pulses)."""
    profile = world.profile
    views, used = [], []
    for p in poses:
        back = move_and_settle(world, p, gripper=profile.gripper.open_pulse)
        try:
            obs = observe_tag(grab_frames(world, frames), tag_id, min_frames=min(2, frames))
        except TagNotFound:
            continue
        views.append(TagView(pulses=read_pulses(world, reads), corners=np.asarray(obs.corners, dtype=float)))
        used.append(list(back))
    move_and_settle(world, profile.poses.observation, gripper=profile.gripper.open_pulse)
    return views, used


def se3_exp(v: np.ndarray) -> np.ndarray:
    """A small rigid motion from 6 numbers: a rotation vector (rad) then a translation (m)."""
    R, _ = cv2.Rodrigues(np.asarray(v[:3], dtype=float).reshape(3, 1))
    return make_T(R, v[3:6])


def levenberg_marquardt(residual: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, steps: np.ndarray,
                        iterations: int = 50, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimise |residual(x)|^2 from ``x0`` (forward-difference Jacobian with per-parameter ``steps``).
    Returns (x, residual at x, residual at x0)."""
    x = np.asarray(x0, dtype=float).copy()
    h = np.asarray(steps, dtype=float)
    r = residual(x)
    before = r.copy()
    lam = 1e-3
    for _ in range(iterations):
        J = np.empty((len(r), len(x)))
        for k in range(len(x)):
            dx = np.zeros(len(x))
            dx[k] = h[k]
            J[:, k] = (residual(x + dx) - r) / h[k]
        A, g = J.T @ J, J.T @ r
        step = np.zeros(len(x))
        while True:
            step = -np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), g)
            r_new = residual(x + step)
            if r_new @ r_new < r @ r:
                x, r, lam = x + step, r_new, lam * 0.3
                break
            lam *= 10.0
            if lam > 1e8:
                break
        if lam > 1e8 or np.abs(step).max() < tol:
            break
    return x, r, before


def rms_px(e: np.ndarray) -> float:
    """RMS distance of pixel residuals (flattened u, v pairs)."""
    return float(np.sqrt(np.mean(np.sum(np.asarray(e).reshape(-1, 2) ** 2, axis=1))))
