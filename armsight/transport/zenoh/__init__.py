"""ROS 2 over Zenoh, byte-compatible with rmw_zenoh (ROS 2's own Zenoh middleware).

The wire format is pure functions and dataclasses: :mod:`.names` (type names, key expressions, the domain),
:mod:`.attachment` (the 33 bytes on every sample, query and reply), :mod:`.qos` (the QoS field of a
liveliness token), :mod:`.liveliness` (discovery tokens, built and parsed), :mod:`.discovery` (a graph
view from a set of tokens) and :mod:`.ids` (entity ids and GIDs of one session). Only :mod:`.session`,
:mod:`.config` and :mod:`.router` import the ``zenoh`` package, so the format is usable without it.
"""
