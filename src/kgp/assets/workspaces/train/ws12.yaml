format: kgp-workspace/1
name: ws12
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.4153, -0.3855, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, -0.7211]
- name: monitor
  center: [0.579, 0.1943, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, 0.4737]
- name: screwdriver_box
  center: [0.0001, -0.4245, 0.035]
  size: [0.12, 0.26, 0.07]
  rpy: [0.0, 0.0, -1.6273]
- name: container
  center: [0.1042, 0.5456, 0.09]
  size: [0.3, 0.4, 0.18]
  rpy: [0.0, 0.0, 1.235]
