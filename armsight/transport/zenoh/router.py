"""A Zenoh router from the eclipse-zenoh package, for users without ``zenohd`` or ``rmw_zenohd``.

Peers find each other through it (gossip) and talk directly afterwards; traffic between machines whose
peers cannot reach each other goes through it.
"""

from __future__ import annotations

import json
import time

from armsight.errors import ConfigError
from armsight.transport.zenoh.config import Endpoint, SessionSettings, open_zenoh, router_settings

LOCATORS_WAIT_S = 60.0  # a hang guard: the router answers its own admin space at once unless starved
ASK_S = 2.0


class ZenohRouter:
    """A router session; open on construction, ``close`` ends it."""

    def __init__(self, listen=()) -> None:
        self.settings: SessionSettings = router_settings(listen)
        # Read-only admin space: how the router tells the port it bound (``:0``) and whom it serves.
        self._z = open_zenoh(self.settings, {"adminspace/enabled": "true",
                                             "adminspace/permissions": '{"read": true, "write": false}'})
        self.zid = str(self._z.zid())

    @property
    def endpoints(self) -> tuple[Endpoint, ...]:
        return self.settings.listen

    def locators(self, timeout: float = LOCATORS_WAIT_S) -> list[str]:
        """Where the router listens, as bound (a ``:0`` port resolved; ``0.0.0.0`` as each address).

        Asked of the router's own admin space until it answers: on a loaded machine one ask may time out,
        and the endpoints as given (``:0``) are no address anyone can connect to."""
        deadline = time.monotonic() + timeout
        while True:
            for reply in self._z.get(f"@/{self.zid}/router", timeout=ASK_S):
                if reply.ok is not None:
                    return list(json.loads(reply.ok.payload.to_string()).get("locators", []))
            if time.monotonic() > deadline:
                raise ConfigError(f"the Zenoh router did not say where it listens within {timeout:g} s",
                                  key="--listen", value=" ".join(str(e) for e in self.endpoints))

    def peers(self) -> list[str]:
        return [str(z) for z in self._z.info.peers_zid()]

    def close(self) -> None:
        if not self._z.is_closed():
            self._z.close()

    def __enter__(self) -> ZenohRouter:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()
