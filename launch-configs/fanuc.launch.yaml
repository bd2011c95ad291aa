# hodyn on the Fanuc single-joint arm, the YAML form of fanuc.launch.xml:
#   ros2 launch launch-configs/fanuc.launch.yaml namespace:=fanuc
launch:
  - arg:
      name: namespace
      default: fanuc
  - arg:
      name: hodyn
      default: hodyn
  - executable:
      name: hodyn_$(var namespace)
      output: screen
      cmd: >-
        $(var hodyn) serve --config $(dirname)/fanuc.params.yaml
        --ros-args -r __ns:=/$(var namespace)
        -p robot_description_file:=$(dirname)/../robots/fanuc_arm.urdf
