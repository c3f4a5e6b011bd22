"""armsight sim export."""

from __future__ import annotations

import mujoco

from armsight.cli.main import main


def test_export_writes_the_scene_and_says_what_it_wrote(tmp_path, capsys):
    out = tmp_path / "viewer"
    assert main(["sim", "export", "--out", str(out), "--seed", "4", "--blocks", "5"]) == 0
    printed = capsys.readouterr().out
    assert str(out / "scene.xml") in printed
    files = sorted(p.name for p in out.iterdir())
    assert files == ["calib.png", "scene.xml", "tag1.png", "tag2.png", "tag3.png"]
    for name in files:
        if name != "scene.xml":
            assert name in printed
    m = mujoco.MjModel.from_xml_path(str(out / "scene.xml"))
    assert m.nkey == 1 and m.key("home").id == 0
    assert sum(1 for i in range(m.nbody) if m.body(i).name.startswith("block")) == 5


def test_the_same_seed_writes_the_same_scene(tmp_path, capsys):
    for name in ("a", "b"):
        assert main(["sim", "export", "--out", str(tmp_path / name), "--seed", "9"]) == 0
    assert (tmp_path / "a" / "scene.xml").read_bytes() == (tmp_path / "b" / "scene.xml").read_bytes()


def test_an_out_folder_that_is_a_file_is_a_one_line_error(tmp_path, capsys):
    f = tmp_path / "scene.xml"
    f.write_text("not a folder")
    assert main(["sim", "export", "--out", str(f)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "not a folder" in err and len(err.strip().splitlines()) == 1


def test_the_profile_flag_picks_the_arm(tmp_path, capsys):
    import numpy as np

    out = tmp_path / "rail"
    assert main(["sim", "export", "--out", str(out), "--blocks", "0", "--profile", "jetarm_rail"]) == 0
    m = mujoco.MjModel.from_xml_path(str(out / "scene.xml"))
    d = mujoco.MjData(m)
    d.qpos[:] = m.key("home").qpos
    mujoco.mj_forward(m, d)
    from armsight.robot.kinematics import forward_kinematics_pulses
    from armsight.robot.profile_registry import get_profile

    fk = forward_kinematics_pulses([500, 520, 210, 50, 500], get_profile("jetarm_rail")).position
    assert np.linalg.norm(d.site("tool_site").xpos - fk) < 1e-6
