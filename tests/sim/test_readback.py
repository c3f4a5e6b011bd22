"""A frame read back in the framebuffer's own format: the bytes of mujoco.Renderer's RGB read, as BGR."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from armsight.robot.profile_registry import get_profile
from armsight.sim.scenario import ScenarioConfig
from armsight.sim.workcell import Workcell

JETARM = get_profile("jetarm")


def _reference(renderer, data, camera: str, option=None) -> np.ndarray:
    renderer.update_scene(data, camera=camera, scene_option=option)
    return cv2.cvtColor(renderer.render(), cv2.COLOR_RGB2BGR)


@pytest.mark.parametrize("realism", ["nominal", "realistic"])
def test_wrist_and_overview_frames_are_the_renderers_bytes(realism):
    # Frame after frame while the arm moves: the pinhole (or, realistic, the wide distorted canvas) and the overview
    # equal what mujoco.Renderer reads back as RGB, channels swapped.
    import mujoco

    w = Workcell(ScenarioConfig(seed=4, blocks=6, calibration_tag=True, realism=realism), JETARM)
    try:
        wide = w._distortion is not None
        cam, size = ("wrist_wide", w._distortion.canvas) if wide else ("wrist", (640, 480))
        ref_wrist = mujoco.Renderer(w.model, height=size[1], width=size[0])
        ref_wrist.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
        ref_over = mujoco.Renderer(w.model, height=240, width=320)
        try:
            w.bus.move(0.5, list(zip(JETARM.arm_servo_ids, JETARM.poses.home, strict=True)))
            for _ in range(3):
                w.advance(0.2)
                ours = w._render_colour("wrist_wide" if wide else "wrist", *size, cam, w._wrist_opt)
                assert ours.shape == (size[1], size[0], 3) and ours.flags.c_contiguous
                assert np.array_equal(ours, _reference(ref_wrist, w.data, cam, w._wrist_opt))
                over = w.render_overview(320, 240)
                assert np.array_equal(over, _reference(ref_over, w.data, "overview"))
                assert over.std() > 10  # a scene, not a cleared buffer
            # The frames after the first left out what the wrist camera cannot see (sim/frustum.py).
            assert w._culls["wrist_wide" if wide else "wrist"].outside(w.data).sum() > 10
        finally:
            ref_wrist.close()
            ref_over.close()
    finally:
        w.close()


def test_each_frame_is_an_array_of_its_own():
    # Apps keep frames: the next render must not write into the last one handed out.
    w = Workcell(ScenarioConfig(seed=2, blocks=4), JETARM)
    try:
        first = w.render_pinhole_wrist()
        kept = first.copy()
        w.bus.move(0.3, list(zip(JETARM.arm_servo_ids, JETARM.poses.home, strict=True)))
        w.advance(0.3)
        second = w.render_pinhole_wrist()
        assert second is not first and not np.shares_memory(first, second)
        assert np.array_equal(first, kept) and not np.array_equal(first, second)
    finally:
        w.close()


def test_a_multisampled_buffer_keeps_mujocos_resolve():
    # Renderers on a buffer with samples read through mjr_readPixels (the blit that resolves them).
    import mujoco  # after armsight.sim.workcell (above) chose the headless backend

    from armsight.sim.readback import ColourReader

    m = mujoco.MjModel.from_xml_string(
        '<mujoco><visual><quality offsamples="4"/></visual><worldbody><light pos="0 0 2"/>'
        '<geom type="box" size=".3 .2 .1" rgba="0.8 0.3 0.2 1"/>'
        '<camera name="c" pos="0 -1 1" xyaxes="1 0 0 0 0.7 0.7"/></worldbody></mujoco>')
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    r = mujoco.Renderer(m, height=60, width=80)
    try:
        assert r._mjr_context.offSamples == 4
        r.update_scene(d, camera="c")
        ours = ColourReader(r).render()
        assert np.array_equal(ours, cv2.cvtColor(r.render(), cv2.COLOR_RGB2BGR))
        assert ours.std() > 10
    finally:
        r.close()


def test_reading_back_leaves_pyopengls_gl_module_unloaded():
    # Its GL module weighs 10 MB in every rendering process (eval sorting reports rss): the three calls go through
    # ctypes on the library MuJoCo's context glue loaded.
    import subprocess
    import sys

    code = ("import sys\n"
            "from armsight.robot.profile_registry import get_profile\n"
            "from armsight.sim.scenario import ScenarioConfig\n"
            "from armsight.sim.workcell import Workcell\n"
            "w = Workcell(ScenarioConfig(seed=0, blocks=2), get_profile('jetarm'))\n"
            "assert w.render_wrist().std() > 10 and w.render_overview().std() > 10\n"
            "print('OpenGL.GL' in sys.modules)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "False"
