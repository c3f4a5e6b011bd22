"""The course's topic and service names, in one place (``~`` is the node's own name)."""

IMAGE_RAW = "/depth_cam/rgb/image_raw"
CAMERA_INFO = "/depth_cam/rgb/camera_info"
RESULT_IMAGE = "/color_detection/result_image"
SERVO_CONTROLLER = "servo_controller"  # ServosPosition, resolves to /servo_controller
SERVO_STATES = "/controller_manager/servo_states"  # ServoStateList: pulses read back from the bus
JOINT_STATES = "/controller_manager/joint_states"  # JointState: the same, as joint angles in radians
ROSOUT = "/rosout"  # rcl_interfaces/msg/Log: every log record
EVENTS = "~/events"  # armsight_msgs/msg/Event: an app's progress
SET_POSE_TARGET = "/kinematics/set_pose_target"

# The private services an app of the course offers.
ENTER = "~/enter"
EXIT = "~/exit"
START = "~/start"
STOP = "~/stop"
ENABLE_SORTING = "~/enable_sorting"
SET_TARGET = "~/set_target"
INIT_FINISH = "~/init_finish"
HEARTBEAT = "~/heartbeat"
