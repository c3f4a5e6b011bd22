"""The error for bytes or keys from the network that do not follow rmw_zenoh's format."""

from __future__ import annotations

from armsight.errors import ArmsightError


class WireFormatError(ArmsightError, ValueError):
    """A key expression, liveliness token or attachment that is not rmw_zenoh's; says what and why.

    Peers are not trusted: whoever reads the network drops what raises this (as rmw_zenoh drops samples
    without an attachment) instead of failing.
    """
