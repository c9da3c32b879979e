format: kgp-workspace/1
name: ws08
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.3817, 0.3205, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, 0.8642]
- name: monitor
  center: [0.6597, -0.2064, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, -0.3932]
- name: screwdriver_box
  center: [0.0001, 0.5347, 0.035]
  size: [0.12, 0.26, 0.07]
  rpy: [0.0, 0.0, 1.7885]
- name: container
  center: [0.1404, -0.4429, 0.09]
  size: [0.3, 0.4, 0.18]
  rpy: [0.0, 0.0, -1.3143]
