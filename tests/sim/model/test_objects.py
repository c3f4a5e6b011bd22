"""Blocks, tag blocks and the carrier."""

from __future__ import annotations

import numpy as np

from armsight.sim.colors import inside_thresholds
from armsight.sim.model.objects import BLOCK_RGB, TAG_BLOCK_RGB, block_rgb, block_shades, objects
from armsight.sim.scenario import ScenarioConfig, layout_blocks


def test_block_colours_come_from_one_lookup():
    assert block_rgb("red") == BLOCK_RGB["red"] and block_rgb("tag2") == TAG_BLOCK_RGB
    placements = layout_blocks(ScenarioConfig(seed=2, labels=["green", "tag1"]))
    xml = "\n".join(objects(placements).worldbody)
    assert f'rgba="{" ".join(f"{c:.9g}" for c in BLOCK_RGB["green"])} 1"' in xml
    assert 'material="mat_tag1"' in xml


def test_shades_stay_inside_the_thresholds_and_only_colour_blocks_get_one():
    placements = layout_blocks(ScenarioConfig(seed=4, blocks=6))
    shades = block_shades(placements, np.random.default_rng(0))
    assert set(shades) == {p.name for p in placements if not p.label.startswith("tag")}
    for p in placements:
        if p.name in shades:
            assert shades[p.name] != block_rgb(p.label) and inside_thresholds(p.label, shades[p.name])


def test_the_carrier_holds_what_the_target_names():
    face = objects([], moving_target="face")
    assert "face.png" in face.files and 'name="carrier_face"' in face.worldbody[0]
    tag = objects([], moving_target="tag3")
    assert 'name="carrier_tag"' in tag.worldbody[0] and "mat_tag3" in tag.worldbody[0]
    assert objects([]).worldbody == []
