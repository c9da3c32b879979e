format: kgp-workspace/1
name: ws07
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.0882, -0.54, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, -1.6084]
- name: monitor
  center: [0.5998, -0.2851, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, -0.244]
- name: screwdriver_box
  center: [0.4639, 0.2256, 0.035]
  size: [0.12, 0.26, 0.07]
  rpy: [0.0, 0.0, 0.7385]
- name: container
  center: [0.1297, 0.5025, 0.09]
  size: [0.3, 0.4, 0.18]
  rpy: [0.0, 0.0, 1.2285]
