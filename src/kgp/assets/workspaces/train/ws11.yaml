format: kgp-workspace/1
name: ws11
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.0939, 0.5325, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, 1.2653]
- name: monitor
  center: [0.4842, -0.4363, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, -0.5694]
- name: screwdriver_box
  center: [0.0292, -0.556, 0.035]
  size: [0.12, 0.26, 0.07]
  rpy: [0.0, 0.0, -1.415]
- name: container
  center: [0.48, 0.173, 0.09]
  size: [0.3, 0.4, 0.18]
  rpy: [0.0, 0.0, 0.4644]
