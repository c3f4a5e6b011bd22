"""The arm itself: its profile (one source of truth), kinematics, trajectories, the servo-bus interface."""
