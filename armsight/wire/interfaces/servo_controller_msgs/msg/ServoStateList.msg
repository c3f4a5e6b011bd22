std_msgs/Header header
servo_controller_msgs/ServoState[] servo_state
