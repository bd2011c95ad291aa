# Kinetic energy (order 0) and the acceleration energies of order 1 (Appell's function), 2 and 3,
# E^(p) = 1/2 sum_i integral |d^(p+1) x / dt^(p+1)|^2 dm, in J/s^(2p), for the whole robot and per link.
std_msgs/Header header
float64 kinetic
float64 first_order
float64 second_order
float64 third_order
string[] link_name
float64[] kinetic_per_link
float64[] first_order_per_link
float64[] second_order_per_link
float64[] third_order_per_link
