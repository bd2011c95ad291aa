# hodyn on a 7-DOF arm given its URDF, the YAML form of arm7.launch.xml:
#   ros2 launch launch-configs/arm7.launch.yaml urdf:=/path/to/panda_arm.urdf namespace:=panda
launch:
  - arg:
      name: urdf
  - arg:
      name: namespace
      default: arm
  - arg:
      name: hodyn
      default: hodyn
  - executable:
      name: hodyn_$(var namespace)
      output: screen
      cmd: >-
        $(var hodyn) serve --config $(dirname)/arm7.params.yaml
        --ros-args -r __ns:=/$(var namespace)
        -p robot_description_file:=$(var urdf)
