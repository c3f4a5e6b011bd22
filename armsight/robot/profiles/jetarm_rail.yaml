# The JetArm on the sliding-rail chassis: only what differs from the fixed base.
extends: jetarm
name: jetarm_rail
description: Hiwonder JetArm on the sliding-rail chassis
links:
  base_height: 0.16314916202  # table to shoulder axis
