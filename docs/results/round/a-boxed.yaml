format: kgp-workspace/1
name: a-boxed
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.0954, 0.5151, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, 1.5262]
- name: monitor
  center: [0.603, -0.2358, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, -0.5676]
- name: screwdriver_box
  center: [0.5171, 0.2445, 0.035]
  size: [0.07, 0.07, 0.26]
  rpy: [-1.5708, 0.0, 0.351]
- name: container
  center: [0.1024, -0.5125, 0.09]
  size: [0.34, 0.34, 0.18]
- name: post
  center: [0.42, -0.02, 0.3]
  size: [0.1, 0.1, 0.6]
- name: ball
  center: [-0.25, 0.3, 0.45]
  size: [0.2, 0.2, 0.2]
