# Time derivatives 0..5 of each joint coordinate at header.stamp, from the fitted C4 quintic spline.
# All arrays follow the joint order of name[]. SI units (rad or m, per second^k).
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] acceleration
float64[] jerk
float64[] snap
float64[] crackle
