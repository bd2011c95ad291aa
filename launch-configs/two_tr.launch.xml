<!-- hodyn on the 2TR robot (robots/two_tr.urdf, joints q1 q2 q3), in its own namespace.
     ros2 launch launch-configs/two_tr.launch.xml namespace:=two_tr -->
<launch>
  <arg name="namespace" default="two_tr"/>
  <arg name="hodyn" default="hodyn"/>
  <executable name="hodyn_$(var namespace)" output="screen"
      cmd="$(var hodyn) serve --config $(dirname)/two_tr.params.yaml --ros-args -r __ns:=/$(var namespace) -p robot_description_file:=$(dirname)/../robots/two_tr.urdf"/>
</launch>
