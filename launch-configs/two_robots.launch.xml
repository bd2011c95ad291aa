<!-- Two robots side by side on one domain, each hodyn in its own namespace (no cross-talk:
     tests/interop/test_node_namespaces.py):
     ros2 launch launch-configs/two_robots.launch.xml -->
<launch>
  <include file="$(dirname)/fanuc.launch.xml">
    <arg name="namespace" value="robot1"/>
  </include>
  <include file="$(dirname)/two_tr.launch.xml">
    <arg name="namespace" value="robot2"/>
  </include>
</launch>
