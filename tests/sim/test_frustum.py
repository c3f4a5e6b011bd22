"""Geoms wholly outside a camera's frustum: left out of the scene without changing a pixel."""

from __future__ import annotations

import numpy as np
import pytest

from armsight.robot.profile_registry import get_profile
from armsight.sim.scenario import ScenarioConfig
from armsight.sim.workcell import Workcell

JETARM = get_profile("jetarm")

# A camera at the origin looking down -z (fovy 60: the side planes at 30 degrees), and spheres in and around
# its view.
_SPHERES = {
    "inside": (0.0, 0.0, -1.0, 0.1),
    "behind": (0.0, 0.0, 1.0, 0.1),
    "beside": (3.0, 0.0, -1.0, 0.1),
    "above": (0.0, 3.0, -1.0, 0.1),
    "beyond_far": (0.0, 0.0, -40.0, 0.5),
    # Centred outside the right plane (x = 0.77 at this depth is its edge at 4:3) but reaching in.
    "straddling_right": (0.86, 0.0, -1.0, 0.1),
    # Centred beyond the far plane (20 m: zfar x extent) but reaching in.
    "straddling_far": (4.0, 0.0, -20.2, 0.5),
}


def _model(shadows: bool = False):  # type: ignore[no-untyped-def]
    import mujoco  # after armsight.sim.workcell (above) chose the headless backend

    geoms = "".join(f'<geom name="{n}" type="sphere" size="{r}" pos="{x} {y} {z}" rgba="0.8 0.4 0.2 1"/>'
                    for n, (x, y, z, r) in _SPHERES.items())
    xml = ('<mujoco><visual><quality offsamples="0"/><map znear="0.01" zfar="5"/></visual>'
           '<statistic extent="4" center="0 0 -1"/><worldbody>'
           f'<light pos="0 0 1" dir="0 0 -1" castshadow="{str(shadows).lower()}"/>'
           f'<camera name="c" pos="0 0 0" fovy="60"/>{geoms}</worldbody></mujoco>')
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d


def test_spheres_wholly_outside_are_culled_and_leaving_them_out_changes_no_pixel():
    import mujoco

    from armsight.sim.frustum import FrustumCull

    m, d = _model()
    r = mujoco.Renderer(m, height=120, width=160)
    try:
        r.update_scene(d, camera="c")
        cull = FrustumCull(m, m.camera("c").id, r.scene.camera[0], 160 / 120)
        out = {m.geom(i).name: bool(v) for i, v in enumerate(cull.outside(d))}
        assert out == {"inside": False, "behind": True, "beside": True, "above": True, "beyond_far": True,
                       "straddling_right": False, "straddling_far": False}
        full = r.render()
        for name in _SPHERES:
            g = m.geom(name).id
            m.geom_group[g] = 5  # not drawn
            r.update_scene(d, camera="c")
            without = r.render()
            m.geom_group[g] = 0
            # Culled spheres draw nothing; each kept one draws something (none is kept for nothing).
            assert np.array_equal(without, full) == out[name], name
    finally:
        r.close()


def test_the_workcell_leaves_out_what_its_wrist_camera_cannot_see_and_restores_the_groups():
    w = Workcell(ScenarioConfig(seed=0, blocks=6, calibration_tag=False), JETARM)
    try:
        groups = w.model.geom_group.copy()
        w.render_wrist()
        w.advance(0.1)
        w.render_wrist()  # the second frame is made with the camera's frustum known
        out = w._culls["wrist"].outside(w.data)
        names = {w.model.geom(int(i)).name for i in np.where(out)[0]}
        # Behind the camera: the arm below the wrist; beside the view: place-zone outlines.
        assert {"base_plate", "upper_arm", "forearm"} <= names and any(n.startswith("zone_") for n in names)
        assert "table" not in names and "work_area" not in names
        # The hidden calibration tag stays hidden, the culled geoms are back in their groups.
        assert np.array_equal(w.model.geom_group, groups)
    finally:
        w.close()


def test_a_geom_out_of_view_still_shows_through_a_shadow_so_shadows_turn_culling_off():
    import mujoco

    from armsight.sim.frustum import cullable

    m, d = _model(shadows=True)
    assert not cullable(m) and cullable(_model()[0])
    r = mujoco.Renderer(m, height=120, width=160)
    try:
        r.update_scene(d, camera="c")
        full = r.render()
        m.geom_group[m.geom("behind").id] = 5
        r.update_scene(d, camera="c")
        assert not np.array_equal(r.render(), full)  # its shadow falls on what the camera sees
    finally:
        r.close()
    refl = mujoco.MjModel.from_xml_string('<mujoco><asset><material name="mirror" reflectance="0.5"/></asset>'
                                          '<worldbody><geom size="1 1 .1" type="plane" material="mirror"/>'
                                          '<light castshadow="false"/></worldbody></mujoco>')
    assert not cullable(refl)


def test_an_orthographic_camera_is_refused():
    import mujoco

    from armsight.sim.frustum import FrustumCull

    m, d = _model()
    glcam = mujoco.MjvGLCamera()
    glcam.orthographic = 1
    glcam.frustum_near, glcam.frustum_far = 0.01, 5.0
    with pytest.raises(ValueError):
        FrustumCull(m, 0, glcam, 1.0)
