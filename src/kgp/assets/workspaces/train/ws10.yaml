format: kgp-workspace/1
name: ws10
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.1422, -0.4739, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, -1.4855]
- name: monitor
  center: [0.5204, 0.4298, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, 0.9207]
- name: screwdriver_box
  center: [0.0546, 0.4616, 0.035]
  size: [0.12, 0.26, 0.07]
  rpy: [0.0, 0.0, 1.5486]
- name: container
  center: [0.5639, -0.1574, 0.09]
  size: [0.3, 0.4, 0.18]
  rpy: [0.0, 0.0, -0.3475]
