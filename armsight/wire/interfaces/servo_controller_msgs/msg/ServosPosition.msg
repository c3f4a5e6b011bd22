float64 duration
string position_unit
servo_controller_msgs/ServoPosition[] position
