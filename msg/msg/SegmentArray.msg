# Segments that settled since the previous message.
std_msgs/Header header
Segment[] segments
