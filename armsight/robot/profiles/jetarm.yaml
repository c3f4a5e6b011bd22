# The Hiwonder JetArm on its fixed base (numbers: shared/jetarm.md).
# Every joint: angle_deg = sign * deg_per_pulse * (pulse - pulse_centre) + offset_deg.
name: jetarm
description: Hiwonder JetArm, fixed base
joints:
  - {name: j1, servo_id: 1, sign: 1.0, offset_deg: 0.0, lower_deg: -120.0, upper_deg: 120.0,
     servo_model: HTS-35H, description: base yaw,
     deg_per_pulse: 0.24, pulse_min: 0, pulse_max: 1000, pulse_centre: 500}
  - {name: j2, servo_id: 2, sign: -1.0, offset_deg: -90.0, lower_deg: -180.0, upper_deg: 0.0,
     servo_model: HTD-35H, description: shoulder pitch,
     deg_per_pulse: 0.24, pulse_min: 0, pulse_max: 1000, pulse_centre: 500}
  - {name: j3, servo_id: 3, sign: -1.0, offset_deg: 0.0, lower_deg: -120.0, upper_deg: 120.0,
     servo_model: HTD-35H, description: elbow pitch,
     deg_per_pulse: 0.24, pulse_min: 0, pulse_max: 1000, pulse_centre: 500}
  - {name: j4, servo_id: 4, sign: -1.0, offset_deg: -90.0, lower_deg: -200.0, upper_deg: 20.0,
     servo_model: HTD-35H, description: wrist pitch,
     deg_per_pulse: 0.24, pulse_min: 0, pulse_max: 1000, pulse_centre: 500}
  - {name: j5, servo_id: 5, sign: 1.0, offset_deg: 0.0, lower_deg: -120.0, upper_deg: 120.0,
     servo_model: HX-12H, description: wrist roll,
     deg_per_pulse: 0.24, pulse_min: 0, pulse_max: 1000, pulse_centre: 500}
# A higher pulse closes the gripper; cube_closed_pulse holds a 3 cm cube firmly. The fingers travel from
# open_pulse to full_closed_pulse: pulse_min..pulse_max is that travel, refused outside by every command.
gripper: {servo_id: 10, open_pulse: 200, cube_closed_pulse: 540, full_closed_pulse: 700, servo_model: HTS-21H,
          deg_per_pulse: 0.24, pulse_min: 200, pulse_max: 700}
links:  # metres
  base_height: 0.10314916202  # table to shoulder axis
  link1: 0.12941763737  # shoulder to elbow
  link2: 0.12941763737  # elbow to wrist
  link3: 0.05445583202  # wrist axis to the gripper mount
  tool: 0.112  # gripper mount to the point between the finger tips
# Pose of the wrist camera in the tool frame (camera z = tool x = approach axis).
T_tool_cam:
  - [0.0, 0.0, 1.0, -0.101]
  - [-1.0, 0.0, 0.0, 0.0]
  - [0.0, -1.0, 0.0, 0.05]
  - [0.0, 0.0, 0.0, 1.0]
poses:  # pulses of servos 1..5
  observation: [500, 520, 210, 50, 500]
  home: [500, 560, 130, 115, 500]
  pick_pitch_deg: 80.0
  pitch_range_deg: [-90.0, 90.0]
  retreat_position: [0.11, 0.0, 0.09]
  retreat_pitch_deg: 73.0
# Bus servos: roughly 0.2 s per 60 degrees at full speed (the simulator's speed cap).
max_speed_deg_per_s: 300.0
