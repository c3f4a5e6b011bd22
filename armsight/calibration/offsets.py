"""Per-axis offsets: blocks at known points, seen from the observation pose -> calibration.yaml's ``pixel``.

Each block's top-face centre is detected (the vision package's sorting detector) and mapped with the
vendor's method (transform.yaml, the plane shifted to the block top, no correction); the known points are
matched nearest-first, and per axis a line true = scale * mapped + offset is fitted by least squares
(x and y; z is left at scale 1, offset 0 since the vendor's method sets z to the plane's height).

Whether the correction helps is a question for blocks it was not fitted on (:func:`heldout_check`): each
layout is a fresh visit of the observation pose, and a servo stops anywhere inside its deadband, so every
visit's camera sits a little differently (a millimetre or two on the table at the simulator's harsh level).
A correction fitted on a few visits learns those visits as much as any lasting bias of transform.yaml, and
a scale fitted over the work area's 9 cm learns them most; scored on a layout left out, such a correction
can be worse than none. A real user does the same check: lay the blocks out again, somewhere else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armsight.errors import ArmsightError
from armsight.geometry.axis_correction import AxisCorrection


@dataclass
class OffsetFit:
    correction: AxisCorrection
    pairs: int
    rms_before_mm: float
    rms_after_mm: float
    residuals_mm: np.ndarray  # (N, 2) after the correction


def match_nearest(measured: np.ndarray, known: np.ndarray, gate: float = 0.02) -> list[tuple[int, int]]:
    """One-to-one pairs (measured index, known index), nearest first, within ``gate`` metres (x, y)."""
    m = np.asarray(measured, dtype=float)[:, :2]
    k = np.asarray(known, dtype=float)[:, :2]
    if len(m) == 0 or len(k) == 0:
        return []
    d = np.linalg.norm(m[:, None, :] - k[None, :, :], axis=2)
    pairs, used_m, used_k = [], set(), set()
    for flat in np.argsort(d, axis=None):
        i, j = divmod(int(flat), len(k))
        if d[i, j] > gate:
            break
        if i in used_m or j in used_k:
            continue
        pairs.append((i, j))
        used_m.add(i)
        used_k.add(j)
    return pairs


def fit_axis_correction(measured: np.ndarray, known: np.ndarray, fit_scale: bool = True) -> OffsetFit:
    """Per axis (x, y): known = scale * measured + offset, least squares. Needs 2 points (3 with scale)."""
    m = np.asarray(measured, dtype=float).reshape(-1, 3)
    k = np.asarray(known, dtype=float).reshape(-1, 3)
    need = 3 if fit_scale else 1
    if len(m) < need:
        raise ArmsightError(f"offsets need at least {need} matched blocks; got {len(m)}")
    scale, offset = np.ones(3), np.zeros(3)
    for a in (0, 1):
        if fit_scale and np.ptp(m[:, a]) > 0.02:
            A = np.column_stack([m[:, a], np.ones(len(m))])
            (scale[a], offset[a]), *_ = np.linalg.lstsq(A, k[:, a], rcond=None)
        else:  # the points do not spread along this axis: a scale would be guesswork
            offset[a] = float(np.mean(k[:, a] - m[:, a]))
    corr = AxisCorrection(offset=offset, scale=scale)
    before = (m - k)[:, :2]
    after = (corr.apply(m) - k)[:, :2]
    rms = lambda e: float(np.sqrt(np.mean(np.sum(e**2, axis=1)))) * 1000  # noqa: E731
    return OffsetFit(correction=corr, pairs=len(m), rms_before_mm=rms(before), rms_after_mm=rms(after),
                     residuals_mm=after * 1000)


HELPS = 0.95  # a correction is kept when it brings the held-out median error below this fraction of none's


@dataclass
class HeldOutCheck:
    """Leave one layout out: the median error of its blocks without a correction and with the one fitted on
    the other layouts (mm, horizontal), pooled over every layout left out."""

    layouts: int
    before_mm: float
    after_mm: float

    @property
    def helps(self) -> bool:
        return self.after_mm < HELPS * self.before_mm

    def as_dict(self) -> dict:
        return {"layouts": self.layouts, "heldout_before_mm": round(self.before_mm, 4),
                "heldout_after_mm": round(self.after_mm, 4), "helps": self.helps}


def heldout_check(layouts: list[tuple[np.ndarray, np.ndarray]], fit_scale: bool = False) -> HeldOutCheck | None:
    """:class:`HeldOutCheck` over ``layouts`` ((measured, known) pairs of arrays, one per layout); None with
    fewer than two layouts that have blocks."""
    layouts = [(np.asarray(m, float).reshape(-1, 3), np.asarray(k, float).reshape(-1, 3)) for m, k in layouts]
    layouts = [(m, k) for m, k in layouts if len(m)]
    if len(layouts) < 2:
        return None
    before, after = [], []
    for i, (m, k) in enumerate(layouts):
        rest_m = np.concatenate([x for j, (x, _) in enumerate(layouts) if j != i])
        rest_k = np.concatenate([y for j, (_, y) in enumerate(layouts) if j != i])
        try:
            corr = fit_axis_correction(rest_m, rest_k, fit_scale=fit_scale).correction
        except ArmsightError:
            return None
        before += list(np.linalg.norm((m - k)[:, :2], axis=1))
        after += list(np.linalg.norm((corr.apply(m) - k)[:, :2], axis=1))
    return HeldOutCheck(layouts=len(layouts), before_mm=float(np.median(before)) * 1000,
                        after_mm=float(np.median(after)) * 1000)


def block_top_pixels(image: np.ndarray, camera, T_world_cam: np.ndarray, detector=None) -> list[tuple[str, np.ndarray]]:
    """(label, top-face centre pixel) of every block the sorting detector finds in ``image``.

    ``camera`` is a :class:`armsight.geometry.camera_model.CameraModel`; ``T_world_cam`` the pose the
    detector's top-face fit assumes (the calibrated one).
    """
    from armsight.geometry.table_mapping import TableMapping
    from armsight.vision.sorting_detector import SortingDetector

    det = detector or SortingDetector()
    det.set_camera(TableMapping(camera, T_world_cam))
    return [(d.label, np.array(d.center, dtype=float)) for d in det.detect(image)]


def measure_blocks(world, transform, height: float, detector=None) -> list[tuple[str, np.ndarray]]:
    """At the observation pose: every detected block's top centre mapped the vendor's way, uncorrected."""
    from armsight.calibration.extrinsics import grab_frames, move_and_settle
    from armsight.geometry.table_mapping import VendorTableMapping

    profile = world.profile
    move_and_settle(world, profile.poses.observation, gripper=profile.gripper.open_pulse)
    frames = grab_frames(world, 1)
    if not frames:
        raise ArmsightError("the camera gave no frame")
    camera = world.camera_info
    mapping = VendorTableMapping(camera, transform)
    found = block_top_pixels(frames[0], camera, transform.T_world_cam, detector)
    return [(label, mapping.pixel_to_world(px, height, correct=False)) for label, px in found]
