# Every object detected in one camera frame (header: the frame's stamp and camera frame).
std_msgs/Header header
armsight_msgs/ObjectInfo[] objects
