# The calibration tag (tag36h11 id 100) at the work-area centre, seen from the observation pose
# [500, 520, 210, 50, 500] of the simulated JetArm with the nominal camera mount (jetarm.md); made by
# armsight.calibration.extrinsics.nominal_transform(). Vendor format: extristric = the tag's translation in
# the camera frame, then its rotation rows. On a real arm: armsight calibrate extrinsics --robot board:/dev/rrc
extristric:
- [-0.009, 0.027235970461, 0.226918983636]
- [0.0, 1.0, 0.0]
- [0.992114701314, 0.0, -0.125333233564]
- [-0.125333233564, 0.0, -0.992114701314]
corners:
- [0.065, 0.0835, 0.0]
- [-0.065, 0.0835, 0.0]
- [-0.065, -0.0835, 0.0]
- [0.065, -0.0835, 0.0]
- [0.0, 0.0, 0.0]
white_area_pose_world:
- [1.0, 0.0, 0.0, 0.1655]
- [0.0, 1.0, 0.0, 0.009]
- [0.0, 0.0, 1.0, 0.0]
- [0.0, 0.0, 0.0, 1.0]
white_area_pose_cam:
- [0.0, 1.0, 0.0, -0.009]
- [0.992114701314, 0.0, -0.125333233564, 0.027235970461]
- [-0.125333233564, 0.0, -0.992114701314, 0.226918983636]
- [0.0, 0.0, 0.0, 1.0]
hand2cam_tf_matrix:
- [0.0, 0.0, 1.0, -0.101]
- [-1.0, 0.0, 0.0, 0.0]
- [0.0, -1.0, 0.0, 0.05]
- [0.0, 0.0, 0.0, 1.0]
