format: kgp-workspace/1
name: c
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.4657, -0.3702, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, -0.8984]
- name: monitor
  center: [0.6472, 0.2529, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, 0.5678]
- name: screwdriver_box
  center: [0.0029, -0.3615, 0.035]
  size: [0.12, 0.26, 0.07]
  rpy: [0.0, 0.0, -1.7214]
- name: container
  center: [0.1172, 0.5095, 0.09]
  size: [0.3, 0.4, 0.18]
  rpy: [0.0, 0.0, 1.1741]
