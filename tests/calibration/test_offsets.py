"""calibrate offsets' held-out check: a correction is kept only when it helps blocks it was not fitted on."""

from __future__ import annotations

import numpy as np

from armsight.calibration.offsets import heldout_check


def _layout(rng, shift_mm, noise_mm=0.2, n=8):
    known = np.column_stack([rng.uniform(0.12, 0.21, n), rng.uniform(-0.05, 0.07, n), np.full(n, 0.015)])
    measured = known.copy()
    measured[:, :2] += np.asarray(shift_mm) / 1000 + rng.normal(0, noise_mm / 1000, (n, 2))
    return measured, known


def test_a_lasting_bias_is_corrected_on_the_layout_left_out():
    rng = np.random.default_rng(0)
    layouts = [_layout(rng, (1.5, -1.0)) for _ in range(4)]
    check = heldout_check(layouts)
    assert check is not None and check.helps
    assert check.after_mm < 0.5 < 1.5 < check.before_mm


def test_a_shift_that_differs_every_visit_is_not_kept():
    """Each layout its own visit of the observation pose, the camera a millimetre or two off in its own
    direction each time: a correction fitted on the others makes the one left out worse."""
    rng = np.random.default_rng(1)
    layouts = [_layout(rng, s) for s in ((1.5, 0.0), (-1.5, 0.3), (0.2, 1.6), (-0.3, -1.5))]
    check = heldout_check(layouts)
    assert check is not None and not check.helps
    assert check.as_dict()["helps"] is False


def test_one_layout_cannot_be_checked():
    rng = np.random.default_rng(2)
    assert heldout_check([_layout(rng, (1.0, 1.0))]) is None
