# A bus-servo move for the controller board: every servo ramps to its pulse over duration seconds.
# armsight's reading of the vendor's board package (its text is not in ../shared/jetarm.md): the same shape as
# servo_controller_msgs/ServosPosition without the unit, positions always in pulses.
float64 duration
ros_robot_controller_msgs/ServoPosition[] position
