"""How the graph's traffic leaves the process. ``zenoh``: ROS 2's rmw_zenoh wire format over Zenoh.

Nothing here imports the graph: the graph's transport interface wraps these packages, not the other way.
"""
