# Two robots side by side, the YAML form of two_robots.launch.xml (the second 1.5 s after the
# first, as there):
#   ros2 launch launch-configs/two_robots.launch.yaml
launch:
  - include:
      file: $(dirname)/fanuc.launch.yaml
      arg:
        - name: namespace
          value: robot1
  - timer:
      period: 1.5
      children:
        - include:
            file: $(dirname)/two_tr.launch.yaml
            arg:
              - name: namespace
                value: robot2
