cmake_minimum_required(VERSION 3.10)
project(hodyn_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/JointAccelerations.msg"
  "msg/JointHigherDerivatives.msg"
  "msg/AccelerationEnergies.msg"
  "msg/HigherOrderTorques.msg"
  "msg/Segment.msg"
  "msg/SegmentArray.msg"
  "srv/Evaluate.srv"
  "srv/GetSegments.srv"
  "srv/Reset.srv"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
