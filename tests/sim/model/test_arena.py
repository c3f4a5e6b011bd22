"""The arena's lighting and sheet."""

from __future__ import annotations

import numpy as np

from armsight.config.catalogue import default_catalogue
from armsight.sim.model.arena import AMBIENT, AMBIENT_FACTORS, KEY_DIFFUSE, KEY_DIFFUSE_FACTORS, Lighting, arena


def test_varied_lighting_is_seeded_and_within_its_ranges():
    a = Lighting().varied(np.random.default_rng([5, 1]))
    b = Lighting().varied(np.random.default_rng([5, 1]))
    c = Lighting().varied(np.random.default_rng([6, 1]))
    assert a == b and a != c
    assert KEY_DIFFUSE * KEY_DIFFUSE_FACTORS[0] <= a.key_diffuse <= KEY_DIFFUSE * KEY_DIFFUSE_FACTORS[1]
    assert AMBIENT * AMBIENT_FACTORS[0] <= a.ambient <= AMBIENT * AMBIENT_FACTORS[1]
    # Stated to float32 precision, the precision the renderer keeps.
    assert np.float32(a.key_diffuse) == a.key_diffuse


def test_calibration_tag_starts_hidden_unless_asked_and_the_overview_camera_is_optional():
    places = default_catalogue().place_positions
    hidden = "\n".join(arena(Lighting(), places, calibration_tag=False, overview_camera=False).worldbody)
    shown = "\n".join(arena(Lighting(), places, calibration_tag=True).worldbody)
    assert 'name="calibration_tag"' in hidden and 'group="5"' in hidden and 'group="0"' in shown
    assert 'camera name="overview"' in shown and "overview" not in hidden
    for label in ("red", "green", "blue", "tag1", "tag2", "tag3"):
        assert f'name="zone_{label}_0"' in shown
