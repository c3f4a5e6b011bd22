"""Colour thresholds learned from labelled frames (armsight calibrate colors)."""

from __future__ import annotations

import argparse
import json

import cv2
import numpy as np
import pytest

from armsight.calibration.colors import LabelledFrame, fit_box, learn_thresholds, load_marked_frames
from armsight.config.lab_config import load_lab_config
from armsight.errors import ConfigError


def _lab_patch(lab: tuple[int, int, int], spread: int, rng, size=(40, 40)) -> np.ndarray:
    px = np.clip(np.array(lab)[None, None, :] + rng.integers(-spread, spread + 1, size=(*size, 3)), 0, 255)
    return cv2.cvtColor(px.astype(np.uint8), cv2.COLOR_LAB2BGR)


def _frame(rng) -> LabelledFrame:
    """A synthetic frame: a red patch, a green patch, table-brown around them."""
    img = np.zeros((120, 160, 3), np.uint8)
    img[:] = _lab_patch((110, 138, 150), 6, rng, (120, 160))
    img[20:60, 20:60] = _lab_patch((90, 170, 160), 8, rng)
    img[60:100, 100:140] = _lab_patch((120, 80, 160), 8, rng)
    red = np.zeros(img.shape[:2], bool)
    red[20:60, 20:60] = True
    green = np.zeros(img.shape[:2], bool)
    green[60:100, 100:140] = True
    return LabelledFrame(img, {"red": red, "green": green, "table": ~(red | green)})


def test_fit_box_spans_its_pixels_and_leaves_out_the_others():
    rng = np.random.default_rng(0)
    own = rng.normal((100, 170, 160), 5, size=(5000, 3)).clip(0, 255)
    other = rng.normal((100, 145, 150), 3, size=(5000, 3)).clip(0, 255)
    lo, hi = fit_box(own, other)
    inside = np.all((own >= lo) & (own <= hi), axis=1).mean()
    taken = np.all((other >= lo) & (other <= hi), axis=1).mean()
    assert inside > 0.95 and taken <= 0.002
    assert lo[1] > 145  # pulled in on the a side, where the other cloud is


def test_learned_thresholds_keep_the_files_other_colours_and_report_margins():
    rng = np.random.default_rng(1)
    frames = [_frame(rng) for _ in range(8)]
    base = load_lab_config()
    cal = learn_thresholds(frames, ["red", "green"], base)
    assert cal.config.names == base.names  # same colours, same order; the others untouched
    assert cal.config["blue"] == base["blue"] and cal.config["black"] == base["black"]
    red = next(c for c in cal.colours if c.name == "red")
    assert red.heldout_missed is not None and red.heldout_missed < 0.02
    assert red.heldout_taken is not None and red.heldout_taken < 0.01
    assert red.nearest_colour == "green" and red.margin_to_nearest_colour > 20
    assert 0 <= red.margin_to_table < red.margin_to_nearest_colour


def test_marked_frames_from_a_folder(tmp_path):
    rng = np.random.default_rng(2)
    for i in range(4):
        cv2.imwrite(str(tmp_path / f"f{i}.png"), _frame(rng).image)
    labels = {"frames": {f"f{i}.png": [{"label": "red", "rect": [22, 22, 36, 36]},
                                      {"label": "green", "polygon": [[102, 62], [138, 62], [138, 98], [102, 98]]},
                                      {"label": "table", "rect": [0, 100, 160, 20]}] for i in range(4)}}
    (tmp_path / "labels.json").write_text(json.dumps(labels))
    frames = load_marked_frames(tmp_path)
    assert len(frames) == 4 and frames[0].masks["red"].sum() == 36 * 36
    from armsight.cli import calibrate_colors

    out = tmp_path / "lab_config.yaml"
    parser = argparse.ArgumentParser()
    calibrate_colors.add_arguments(parser)
    args = parser.parse_args(["--frames", str(tmp_path), "--colors", "red,green", "--out", str(out), "--json"])
    assert calibrate_colors.main(args) == 0
    learned = load_lab_config(out)
    assert learned["red"] != load_lab_config()["red"] and "yellow" in learned


def test_a_bad_region_names_the_file(tmp_path):
    cv2.imwrite(str(tmp_path / "a.png"), np.zeros((10, 10, 3), np.uint8))
    (tmp_path / "labels.yaml").write_text("frames:\n  a.png:\n    - {label: red, rect: [1, 2]}\n")
    with pytest.raises(ConfigError, match="rect"):
        load_marked_frames(tmp_path)


def test_fit_box_keeps_a_rare_bright_shade_that_no_other_pixel_is_near():
    """A few bright blocks beyond most of the colour's pixels, and warm-lit white a little way above them in L
    but well below in a: the box grows where the others are not, so the bright blocks stay in."""
    rng = np.random.default_rng(3)
    common = rng.normal((80, 170, 160), 4, size=(20 * 400, 3))
    bright = rng.normal((165, 185, 180), 2, size=(2 * 400, 3))
    own = np.vstack([common, bright]).clip(0, 255)
    blocks = np.repeat(np.arange(22), 400)
    white = rng.normal((190, 148, 150), 2, size=(4000, 3)).clip(0, 255)
    table = rng.normal((60, 136, 145), 3, size=(8000, 3)).clip(0, 255)
    lo, hi = fit_box(own, np.vstack([white, table]), blocks, np.repeat([0, 1], [4000, 8000]))
    per_block = np.bincount(blocks, np.all((own >= lo) & (own <= hi), axis=1)) / 400
    assert per_block.min() > 0.9  # every block, the bright ones too
    assert np.all((white >= lo) & (white <= hi), axis=1).mean() <= 0.002
    assert np.all((table >= lo) & (table <= hi), axis=1).mean() <= 0.002
    assert hi[0] >= 170  # L open above the bright shade


def test_fit_box_puts_a_free_bound_half_way_to_the_nearest_other():
    rng = np.random.default_rng(4)
    own = rng.integers(140, 161, size=(3000, 3)).astype(float)
    other = np.full((500, 3), 150.0)
    other[:, 1] = 200.0  # the only others: above own on a, 40 units away
    lo, hi = fit_box(own, other)
    assert hi[1] == 180  # half way from own's top (160) to the first other (200)
    assert lo[1] == 0 and hi[0] == 255  # no other in those directions: the whole channel


def test_simulated_frames_mark_top_faces_inside_the_work_area():
    from armsight.calibration.colors import BACKGROUND, TABLE, simulated_frames
    from armsight.robot.profile_registry import get_profile

    frames = simulated_frames(get_profile("jetarm"), "realistic", scenes=1)
    assert len(frames) == 2
    f = frames[0]
    colour = f.masks["red"] | f.masks["green"] | f.masks["blue"]
    assert colour.any()
    lab = cv2.cvtColor(f.image, cv2.COLOR_BGR2LAB)
    labelled = colour | f.masks[TABLE] | f.masks[BACKGROUND]
    assert not labelled.all()  # outside the work area's region nothing is labelled (distractors aside)
    assert lab[f.masks["red"]][:, 1].mean() > 140  # red is red (a high), not the table's brown
