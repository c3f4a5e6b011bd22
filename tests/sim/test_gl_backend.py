import pytest

from armsight.errors import DeviceError
from armsight.sim import gl_backend


def test_the_chosen_backend_renders():
    chosen = gl_backend.ensure_gl_backend()
    assert chosen in gl_backend.CANDIDATES


def test_an_unknown_backend_fails_its_probe():
    assert gl_backend.probe("no-such-gl", timeout_s=60) is False


def test_no_backend_names_the_debian_packages(monkeypatch):
    monkeypatch.setattr(gl_backend, "_chosen", None)
    monkeypatch.setattr(gl_backend, "probe", lambda backend, timeout_s=60.0: False)
    monkeypatch.delitem(__import__("sys").modules, "mujoco", raising=False)
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    with pytest.raises(DeviceError) as err:
        gl_backend.ensure_gl_backend()
    for pkg in ("libegl1", "libgl1-mesa-dri", "libosmesa6"):
        assert pkg in str(err.value)
