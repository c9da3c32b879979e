format: kgp-workspace/1
name: ws02
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.1594, -0.5245, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, -1.5085]
- name: monitor
  center: [0.6572, -0.1824, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, -0.417]
- name: screwdriver_box
  center: [0.0012, 0.5925, 0.035]
  size: [0.12, 0.26, 0.07]
  rpy: [0.0, 0.0, 1.2995]
- name: container
  center: [0.3801, 0.3214, 0.09]
  size: [0.3, 0.4, 0.18]
  rpy: [0.0, 0.0, 0.7728]
