"""A remote app's view of the world's nodes: bringup gone (the router still reached) ends the run at once; the
network gone is said once, waited for, and the run goes on when the world is back or ends after lost_after."""

import io

import pytest

from armsight.bringup.remote_world import RemoteClock
from armsight.bringup.world_link import WorldLink, WorldLost
from armsight.transport.zenoh.config import SessionSettings

WHO = "/controller_manager (Zenoh session ab12)"


class FakeSession:
    """What the link reads of a Zenoh session: its links and where it connects."""

    def __init__(self) -> None:
        self.settings = SessionSettings.from_flags(connect=["tcp/127.0.0.1:7447"], mode="client")
        self.linked = True

    def routers(self):
        return ["r1"] if self.linked else []

    def peers(self):
        return []


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def link_with(session, now=None, lost_after=30.0):
    err = io.StringIO()
    return WorldLink(session, err=err, lost_after=lost_after, settle=0.05, now=now or Clock()), err


def test_the_world_gone_while_the_router_is_reached_ends_the_run_at_once():
    session = FakeSession()
    link, err = link_with(session)
    with pytest.raises(WorldLost, match=r"went away \(/controller_manager \(Zenoh session ab12\)\) while the "
                       r"Zenoh router is still reached: bringup ended, was killed or lost its own network; the "
                       r"run ends"):
        link.on_change(WHO, False)
    assert err.getvalue() == ""  # the CLI says it, in its one error line


def test_the_network_gone_is_said_once_and_the_world_coming_back_resumes():
    session, now = FakeSession(), Clock()
    link, err = link_with(session, now)
    session.linked = False
    link.on_change(WHO, False)
    assert link.out_of_reach and link.drops == 1
    assert link.clock_stalled(2.0) is True  # said already: the clock says nothing of its own
    link.check()
    now.t += 5.0
    session.linked = True
    link.on_change(WHO, True)
    assert link.out_of_reach  # /clock has not come back yet
    link.clock_back()
    assert not link.out_of_reach
    lines = err.getvalue().splitlines()
    assert lines == [
        f"armsight: warning: lost the world's nodes ({WHO}): no link to the Zenoh router at tcp/127.0.0.1:7447 or "
        "any peer (the network dropped?); the arm stops itself; waiting up to 30 s for them",
        f"armsight: the world's nodes are back after 5.0 s ({WHO}); the run goes on"]


def test_clock_silence_with_no_link_is_the_one_line_and_the_heartbeat_going_after_it_adds_none():
    session, now = FakeSession(), Clock()
    link, err = link_with(session, now)
    assert link.clock_stalled(2.0) is False  # linked: /clock stopped for another reason, the clock says so
    session.linked = False
    link.world = WHO
    assert link.clock_stalled(2.1) is True
    link.on_change(WHO, False)  # with the link gone, no WorldLost
    assert len(err.getvalue().splitlines()) == 1 and "no /clock for 2.1 s and no link" in err.getvalue()


def test_out_of_reach_too_long_ends_the_run():
    session, now = FakeSession(), Clock()
    link, _ = link_with(session, now, lost_after=30.0)
    session.linked = False
    link.on_change(WHO, False)
    now.t += 29.0
    link.check()
    now.t += 2.0
    with pytest.raises(WorldLost, match="out of reach for 31 s: the run ends"):
        link.check()


def test_the_remote_clock_leaves_the_word_to_the_link_when_the_network_is_gone():
    session = FakeSession()
    err = io.StringIO()
    link = WorldLink(session, err=err, lost_after=0.5, settle=0.05)
    clock = RemoteClock(simulated=True, err=err, stall_after=0.1, lost_after=30.0, link=link)
    clock.set_time(1.0)
    session.linked = False
    with pytest.raises(WorldLost, match="out of reach"):
        clock.sleep(1.0)
    text = err.getvalue()
    assert text.count("lost the world's nodes") == 1 and "no /clock from the world's nodes" not in text, text
