# Driving efforts (inverse dynamics) and their first and second time derivatives,
# in the joint order of name[]. Units: N*m (revolute) or N (prismatic), per second^k.
std_msgs/Header header
string[] name
float64[] effort
float64[] effort_first_derivative
float64[] effort_second_derivative
