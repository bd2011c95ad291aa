<!-- hodyn on the Fanuc single-joint arm (robots/fanuc_arm.urdf, joint j3), in its own namespace.
     ros2 launch launch-configs/fanuc.launch.xml namespace:=fanuc
     hodyn is a plain binary (not a colcon package): it must be on PATH, or pass hodyn:=/path/to/hodyn.
     Topics: /<namespace>/joint_accelerations in, /<namespace>/joint_higher_derivatives, ... out;
     services /<namespace>/hodyn/{evaluate,get_segments,reset}. -->
<launch>
  <arg name="namespace" default="fanuc"/>
  <arg name="hodyn" default="hodyn"/>
  <executable name="hodyn_$(var namespace)" output="screen"
      cmd="$(var hodyn) serve --config $(dirname)/fanuc.params.yaml --ros-args -r __ns:=/$(var namespace) -p robot_description_file:=$(dirname)/../robots/fanuc_arm.urdf"/>
</launch>
