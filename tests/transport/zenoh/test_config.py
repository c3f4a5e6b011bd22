"""Session and router settings: loopback unless asked, multicast scouting off."""

import json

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
