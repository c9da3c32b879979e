format: kgp-workspace/1
name: b-boxed
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.4634, -0.4308, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, -0.4703]
- name: monitor
  center: [0.6446, 0.2451, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, 0.5264]
- name: screwdriver_box
  center: [0.0237, -0.4884, 0.035]
  size: [0.07, 0.07, 0.26]
  rpy: [-1.5708, 0.0, -1.2738]
- name: container
  center: [0.1423, 0.5382, 0.09]
  size: [0.34, 0.34, 0.18]
- name: post
  center: [0.4, 0.05, 0.3]
  size: [0.1, 0.1, 0.6]
- name: ball
  center: [-0.25, -0.3, 0.45]
  size: [0.2, 0.2, 0.2]
