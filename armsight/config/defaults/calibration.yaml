# Per-axis corrections, p * scale + offset (vendor format). Identity: what the simulator needs.
pixel:
  offset: [0.0, 0.0, 0.0]
  scale: [1.0, 1.0, 1.0]
kinematics:
  offset: [0.0, 0.0, 0.0]
  scale: [1.0, 1.0, 1.0]
depth:
  offset: [0.0, 0.0, 0.0]
  scale: [1.0, 1.0, 1.0]
