"""Blocks, tag blocks and the carrier."""

from __future__ import annotations

import numpy as np

from armsight.config.catalogue import default_catalogue
from armsight.sim.colors import inside_thresholds
from armsight.sim.model.objects import block_rgb, block_shades, objects
from armsight.sim.scenario import ScenarioConfig, layout_blocks

CAT = default_catalogue()


def test_block_colours_come_from_one_lookup():
    assert block_rgb("red", CAT) == CAT["red"].sim_rgb and block_rgb("tag2", CAT) == (0.93, 0.93, 0.93)
    placements = layout_blocks(ScenarioConfig(seed=2, labels=["green", "tag1"]))
    xml = "\n".join(objects(placements, CAT).worldbody)
    assert f'rgba="{" ".join(f"{c:.9g}" for c in CAT["green"].sim_rgb)} 1"' in xml
    assert 'material="mat_tag1"' in xml


def test_shades_stay_inside_the_thresholds_and_only_colour_blocks_get_one():
    placements = layout_blocks(ScenarioConfig(seed=4, blocks=6))
    shades = block_shades(placements, np.random.default_rng(0), CAT)
    assert set(shades) == {p.name for p in placements if not p.label.startswith("tag")}
    for p in placements:
        if p.name in shades:
            assert shades[p.name] != block_rgb(p.label, CAT) and inside_thresholds(CAT.lab_range(p.label),
                                                                                   shades[p.name])


def test_the_carrier_holds_what_the_target_names():
    face = objects([], CAT, moving_target="face")
    assert "face.png" in face.files and 'name="carrier_face"' in face.worldbody[0]
    tag = objects([], CAT, moving_target="tag3")
    assert 'name="carrier_tag"' in tag.worldbody[0] and "mat_tag3" in tag.worldbody[0]
    assert objects([], CAT).worldbody == []
