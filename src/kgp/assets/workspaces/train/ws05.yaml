format: kgp-workspace/1
name: ws05
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.1438, -0.5324, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, -1.3542]
- name: monitor
  center: [0.6233, 0.2528, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, 0.4951]
- name: screwdriver_box
  center: [0.4246, -0.1698, 0.035]
  size: [0.12, 0.26, 0.07]
  rpy: [0.0, 0.0, -0.551]
- name: container
  center: [0.114, 0.5362, 0.09]
  size: [0.3, 0.4, 0.18]
  rpy: [0.0, 0.0, 1.524]
