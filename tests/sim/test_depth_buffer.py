"""A renderer's depth buffer without stencil: the same pixels as MuJoCo's own depth-stencil buffer."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armsight.robot.profile_registry import get_profile
from armsight.sim.scenario import ScenarioConfig
from armsight.sim.workcell import Workcell

JETARM = get_profile("jetarm")

_SCENE = ('<mujoco><visual><quality offsamples="{samples}"/></visual>'
          '<asset><material name="m" reflectance="{refl}"/></asset><worldbody><light pos="0 0 2"/>'
          '<geom type="box" size=".25 .25 .02" pos="0 0 -.02" rgba=".6 .6 .6 1" material="m"/>'
          '<geom type="box" size=".1 .1 .1" pos="0 0 .1" rgba="0.8 0.3 0.2 1"/>'
          '<geom type="sphere" size=".06" pos=".2 .1 .06" rgba="0.2 0.3 0.8 1"/>'
          '<camera name="c" pos="0 -1 .8" xyaxes="1 0 0 0 0.6 0.8"/></worldbody></mujoco>')


def _pair(refl: float):  # type: ignore[no-untyped-def]
    import mujoco  # after armsight.sim.workcell (above) chose the headless backend

    m = mujoco.MjModel.from_xml_string(_SCENE.format(refl=refl, samples=0))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d, mujoco.Renderer(m, height=120, width=160), mujoco.Renderer(m, height=120, width=160)


@pytest.mark.parametrize("refl", [0.0, 0.4])
def test_depth_only_buffer_renders_the_same_pixels_and_keeps_the_stencil_for_reflections(refl):
    from armsight.sim.depth_buffer import DepthOnly
    from armsight.sim.readback import ColourReader

    m, d, ours, ref = _pair(refl)
    buf = DepthOnly(ours, m)
    try:
        # Reflections mask with the stencil: a reflective material keeps MuJoCo's buffer.
        assert buf.swapped == (refl == 0.0)
        for r in (ours, ref):
            r.update_scene(d, camera="c")
        mine = ColourReader(ours).render()
        theirs = cv2.cvtColor(ref.render(), cv2.COLOR_RGB2BGR)
        assert np.array_equal(mine, theirs)
        assert mine.std() > 10  # a scene, not a cleared buffer
        # MuJoCo's own read paths work on it too: colour, and depth (the buffer that was swapped).
        assert np.array_equal(ours.render(), ref.render())
        ours.enable_depth_rendering()
        ref.enable_depth_rendering()
        assert np.array_equal(ours.render(), ref.render())
    finally:
        buf.close()
        ours.close()
        ref.close()


def test_a_multisampled_buffer_is_left_as_it_is():
    import mujoco

    from armsight.sim.depth_buffer import DepthOnly

    m = mujoco.MjModel.from_xml_string(_SCENE.format(refl=0, samples=4))
    r = mujoco.Renderer(m, height=60, width=80)
    try:
        assert not DepthOnly(r, m).swapped
    finally:
        r.close()


def test_the_workcells_renderers_draw_on_depth_only_buffers():
    # The frames tests/sim/test_readback.py compares with mujoco.Renderer's come from these buffers.
    w = Workcell(ScenarioConfig(seed=1, blocks=4), JETARM)
    try:
        w.render_wrist()
        w.render_overview(320, 240)
        assert len(w._depth_buffers) == 2 and all(b.swapped for b in w._depth_buffers)
    finally:
        w.close()
    assert not w._depth_buffers


def test_reflections_do_use_the_stencil(monkeypatch):
    # Why a reflective material keeps MuJoCo's buffer: swapped anyway, the reflection is not masked to the floor.
    import armsight.sim.depth_buffer as depth_buffer
    from armsight.sim.readback import ColourReader

    m, d, ours, ref = _pair(0.4)
    monkeypatch.setattr(depth_buffer, "stencil_needed", lambda model: False)
    buf = depth_buffer.DepthOnly(ours, m)
    try:
        assert buf.swapped
        for r in (ours, ref):
            r.update_scene(d, camera="c")
        assert not np.array_equal(ColourReader(ours).render(), cv2.cvtColor(ref.render(), cv2.COLOR_RGB2BGR))
    finally:
        buf.close()
        ours.close()
        ref.close()
