# Joint positions (rad or m), velocities and efforts, index-aligned with name; any of the three may be empty.
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
