<!-- hodyn on a robot as it is: next to robot_state_publisher, both reading the robot's
     sensor_msgs/JointState (ros2_control's joint_state_broadcaster, joint_state_publisher or a
     vendor driver) on /joint_states:
     ros2 launch launch-configs/joint_states.launch.xml urdf:=/path/to/robot.urdf
     joint_states:=/my_robot/joint_states reads another topic. robot_state_publisher publishes
     TF and robot_description as usual; hodyn (in `namespace`) the jerk, snap, energies and
     torques of the joints its model moves, ignoring (and saying once) the others: fingers,
     grippers, wheels. Encoder settings: joint_states.params.yaml. -->
<launch>
  <arg name="urdf"/>
  <arg name="namespace" default="arm"/>
  <arg name="joint_states" default="/joint_states"/>
  <arg name="hodyn" default="hodyn"/>
  <node pkg="robot_state_publisher" exec="robot_state_publisher" namespace="$(var namespace)" output="screen">
    <param name="robot_description" value="$(command 'cat $(var urdf)')"/>
    <remap from="joint_states" to="$(var joint_states)"/>
  </node>
  <executable name="hodyn_$(var namespace)" output="screen"
      cmd="$(var hodyn) serve --config $(dirname)/joint_states.params.yaml --ros-args -r __ns:=/$(var namespace) -p robot_description_file:=$(var urdf) -p input.topic:=$(var joint_states)"/>
</launch>
