"""Session and router settings: loopback unless asked, multicast scouting off."""

import json
import os
import signal
import subprocess
import sys

import pytest

from armsight.errors import ConfigError
from armsight.transport.zenoh.config import (
    DEFAULT_ROUTER_ENDPOINT,
    Endpoint,
    SessionSettings,
    router_settings,
    zenoh_config,
)


def test_defaults_stay_on_this_machine():
    settings = SessionSettings()
    assert settings.mode == "peer" and settings.loopback_only
    cfg = settings.to_json5()
    assert json.loads(cfg["connect/endpoints"]) == [DEFAULT_ROUTER_ENDPOINT] == ["tcp/127.0.0.1:7447"]
    assert json.loads(cfg["listen/endpoints"]) == ["tcp/127.0.0.1:0"]
    assert cfg["scouting/multicast/enabled"] == "false"


def test_router_listens_on_loopback_by_default():
    settings = router_settings()
    assert settings.mode == "router" and settings.connect == ()
    assert [str(e) for e in settings.listen] == ["tcp/127.0.0.1:7447"]
    assert not router_settings(["tcp/0.0.0.0:7447"]).loopback_only


def test_flags():
    settings = SessionSettings.from_flags(connect=["tcp/jetson.local:7447"], listen=["tcp/[::1]:0"])
    assert [str(e) for e in settings.connect] == ["tcp/jetson.local:7447"]
    assert settings.listen[0].is_loopback and not settings.connect[0].is_loopback
    assert not settings.loopback_only
    assert SessionSettings.from_flags() == SessionSettings()


@pytest.mark.parametrize("bad", ["127.0.0.1:7447", "tcp/127.0.0.1", "tcp/:7447", "tcp/host:99999", "http/a:1", ""])
def test_bad_endpoints_name_the_flag(bad):
    with pytest.raises(ConfigError, match="--connect"):
        Endpoint.parse(bad)


def test_bad_mode():
    with pytest.raises(ConfigError, match="mode"):
        SessionSettings(mode="broker")


def test_the_zenoh_config_holds_the_settings():
    config = zenoh_config(SessionSettings.from_flags(connect=["tcp/127.0.0.1:7001"]))
    assert json.loads(config.get_json("mode")) == "peer"
    assert json.loads(config.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7001"]
    assert json.loads(config.get_json("listen/endpoints")) == ["tcp/127.0.0.1:0"]
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False


def test_a_client_goes_through_the_router_only():
    settings = SessionSettings.from_flags(connect=["tcp/127.0.0.1:7001"], mode="client")
    assert settings.mode == "client" and settings.listen == () and not settings.gossip
    cfg = settings.to_json5()
    assert json.loads(cfg["mode"]) == "client" and json.loads(cfg["listen/endpoints"]) == []
    assert SessionSettings.from_flags(mode="peer") == SessionSettings()


def test_a_client_that_would_listen_and_an_unknown_mode_are_refused():
    with pytest.raises(ConfigError, match="--listen"):
        SessionSettings.from_flags(listen=["tcp/127.0.0.1:0"], mode="client")
    with pytest.raises(ConfigError, match="--zenoh-mode"):
        SessionSettings.from_flags(mode="router")



# Zenoh's runtime threads are made once per process: the check runs in a fresh interpreter.
_THREAD_MASKS = """
import os, signal
from armsight.transport.zenoh.config import SessionSettings, open_zenoh

def blocked(task):
    for line in open(f"/proc/self/task/{task}/status"):
        if line.startswith("SigBlk:"):
            return int(line.split()[1], 16)

python_threads = set(os.listdir("/proc/self/task"))
before = signal.pthread_sigmask(signal.SIG_BLOCK, [])
session = open_zenoh(SessionSettings(mode="peer", listen=(), connect=()))
after = signal.pthread_sigmask(signal.SIG_BLOCK, [])
print(before == after, [blocked(t) for t in sorted(set(os.listdir("/proc/self/task")) - python_threads)])
session.close()
"""


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="needs Linux's /proc")
def test_zenoh_threads_leave_sigint_and_sigterm_to_python_threads():
    # A kill taken by a Zenoh thread is only noted for Python's handler: a main thread asleep is not woken.
    out = subprocess.run([sys.executable, "-c", _THREAD_MASKS], capture_output=True, text=True, timeout=120,
                         check=True).stdout
    same_mask, zenoh_masks = out.strip().split(" ", 1)
    assert same_mask == "True"  # the caller's own mask as it was
    masks = json.loads(zenoh_masks)
    stop_bits = (1 << (signal.SIGINT - 1)) | (1 << (signal.SIGTERM - 1))
    assert masks and all(m & stop_bits == stop_bits for m in masks)
