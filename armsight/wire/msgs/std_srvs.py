"""std_srvs: the services every node and app serves (``~/init_finish``, ``~/enable_sorting``, ...)."""

from __future__ import annotations

from dataclasses import dataclass

from armsight.wire.registry import Message, Service, service


@service("std_srvs/srv/Trigger")
class Trigger(Service):
    @dataclass(eq=False)
    class Request(Message):
        pass

    @dataclass(eq=False)
    class Response(Message):
        success: bool = False
        message: str = ""


@service("std_srvs/srv/SetBool")
class SetBool(Service):
    @dataclass(eq=False)
    class Request(Message):
        data: bool = False

    @dataclass(eq=False)
    class Response(Message):
        success: bool = False
        message: str = ""
