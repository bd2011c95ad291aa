# Joint acceleration samples, one per joint, in the order of name[].
# Units: rad/s^2 for revolute and continuous joints, m/s^2 for prismatic joints.
std_msgs/Header header
string[] name
float64[] acceleration
