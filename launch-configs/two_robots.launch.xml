<!-- Two robots side by side on one domain, each hodyn in its own namespace (no cross-talk:
     tests/interop/test_node_namespaces.py):
     ros2 launch launch-configs/two_robots.launch.xml
     The second starts 1.5 s after the first: two nodes that start in the same instant can stay
     invisible to an rclpy tool already running (README "Live node", known limitation). -->
<launch>
  <include file="$(dirname)/fanuc.launch.xml">
    <arg name="namespace" value="robot1"/>
  </include>
  <timer period="1.5">
    <include file="$(dirname)/two_tr.launch.xml">
      <arg name="namespace" value="robot2"/>
    </include>
  </timer>
</launch>
