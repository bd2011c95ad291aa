<!-- hodyn on a 7-DOF arm given its URDF (fixed fingers are fine; locked joints must be fixed in
     the URDF), in its own namespace:
     ros2 launch launch-configs/arm7.launch.xml urdf:=/path/to/panda_arm.urdf namespace:=panda
     Set `joints` to choose (and order) the tracked joints: joints:="[panda_joint1, ...]". -->
<launch>
  <arg name="urdf"/>
  <arg name="namespace" default="arm"/>
  <arg name="hodyn" default="hodyn"/>
  <executable name="hodyn_$(var namespace)" output="screen"
      cmd="$(var hodyn) serve --config $(dirname)/arm7.params.yaml --ros-args -r __ns:=/$(var namespace) -p robot_description_file:=$(var urdf)"/>
</launch>
