"""A remote app's view of the world's nodes (``--robot remote``): there, gone for good, or out of reach.

The servo controller's state publisher (``/controller_manager/servo_states``) is bringup's heartbeat: its
liveliness token goes when bringup's process goes, and also when this process loses its network (Zenoh
drops what it learnt over a link that breaks). The two are told apart by this session's own links: when
the token goes while the router (or a peer) is still reached, bringup went away (killed, or ended) and the
scene it held with it, so the run ends at once. When it goes with every link, the network dropped: the app
is told in one line, the world's servo controller stops the arm on its side (its commander went away in
the middle of a move), and the run waits, up to ``lost_after`` seconds, for the token to come back; then
it goes on where it was.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

from armsight.errors import ArmsightError

LOST_AFTER_S = 30.0  # the world out of reach this long: the run ends
# Zenoh may tell of the token's going a moment before it has dropped the broken link itself.
LINK_SETTLE_S = 0.5


class WorldLost(ArmsightError):
    """The remote world's nodes are gone (or out of reach too long): the run cannot go on."""


class WorldLink:
    """See the module docstring. ``on_change(who, alive)`` is the transport's watcher of the heartbeat (it
    runs in the executor's thread); the remote clock tells of ``/clock`` stopping and coming back
    (:meth:`clock_stalled`, :meth:`clock_back`) and calls :meth:`check` while it waits, which raises
    :class:`WorldLost` once the world has been out of reach for ``lost_after`` seconds. Whichever comes
    first, the heartbeat's going or ``/clock``'s stopping with no link left, the app is told once."""

    def __init__(self, session, err: TextIO | None = None, lost_after: float = LOST_AFTER_S,
                 settle: float = LINK_SETTLE_S, now: Callable[[], float] = time.monotonic) -> None:
        self.session = session
        self._err = err
        self.lost_after = lost_after
        self.settle = settle
        self._now = now
        self.world = "/controller_manager"  # who the heartbeat is: its node and Zenoh session, once known
        self.lost_since: float | None = None  # when the world went out of reach (None: it is reached)
        self.drops = 0  # how many times the network was lost and the world waited for
        self._heartbeat_gone = False
        self._clock_quiet = False

    @property
    def out_of_reach(self) -> bool:
        return self.lost_since is not None

    def _say(self, text: str) -> None:
        print(f"armsight: {text}", file=self._err or sys.stderr, flush=True)

    def _linked(self) -> bool:
        return bool(self.session.routers() or self.session.peers())

    def _no_link(self) -> str:
        where = " ".join(str(e) for e in self.session.settings.connect) or "no --connect"
        return f"no link to the Zenoh router at {where} or any peer (the network dropped?)"

    def _lose(self, why: str) -> None:
        self.lost_since = self._now()
        self.drops += 1
        self._say(f"warning: lost the world's nodes ({self.world}): {why}; the arm stops itself; waiting up to "
                  f"{self.lost_after:g} s for them")

    def _maybe_back(self) -> None:
        if self.lost_since is not None and not self._heartbeat_gone and not self._clock_quiet:
            self._say(f"the world's nodes are back after {self._now() - self.lost_since:.1f} s ({self.world}); "
                      "the run goes on")
            self.lost_since = None

    def on_change(self, who: str, alive: bool) -> None:
        self.world = who
        if alive:
            self._heartbeat_gone = False
            self._maybe_back()
            return
        self._heartbeat_gone = True
        if self.lost_since is not None:
            return  # already said (/clock stopped first)
        deadline = time.monotonic() + self.settle
        while self._linked() and time.monotonic() < deadline:
            time.sleep(0.02)
        if self._linked():
            raise WorldLost(f"the world's nodes went away ({who}) while the Zenoh router is still reached: "
                            "bringup ended, was killed or lost its own network; the run ends")
        self._lose(self._no_link())

    def clock_stalled(self, silent: float) -> bool:
        """``/clock`` has been quiet ``silent`` seconds: whether that is said here (the world is out of reach)
        rather than by the clock (the link is there: the world's nodes themselves stopped)."""
        self._clock_quiet = True
        if self.lost_since is not None:
            return True
        if self._linked():
            return False
        self._lose(f"no /clock for {silent:.1f} s and {self._no_link()}")
        return True

    def clock_back(self) -> None:
        self._clock_quiet = False
        self._maybe_back()

    def check(self) -> None:
        if self.lost_since is not None and self._now() - self.lost_since > self.lost_after:
            raise WorldLost(f"the world's nodes ({self.world}) have been out of reach for "
                            f"{self._now() - self.lost_since:.0f} s: the run ends")


def heartbeat_name(session, topic: str) -> str | None:
    """How the transport names the publisher of ``topic`` in another process (its node and Zenoh session),
    or None when there is none."""
    from armsight.transport.zenoh.liveliness import EntityKind

    for info in session.graph(timeout=1.0).endpoints_of(topic, EntityKind.PUBLISHER):
        if info.node.zid != session.zid:
            return f"{info.node.fully_qualified_name} (Zenoh session {info.node.zid})"
    return None
