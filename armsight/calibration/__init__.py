"""Calibration: intrinsics from chessboard views, the tag extrinsics at the observation pose (transform.yaml),
hand-eye (the hand-camera transform) and per-axis offsets (calibration.yaml).

The maths is in pure functions over numpy arrays; the ``run_*`` functions drive a
:class:`armsight.bringup.world.World` (simulated or real) through its servo bus, camera and clock only.
"""
