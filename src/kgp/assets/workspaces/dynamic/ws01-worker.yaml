format: kgp-workspace/2
name: ws01-worker
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.098, -0.4873, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, -1.3729]
- name: monitor
  center: [0.6517, -0.2266, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, -0.6198]
- name: screwdriver_box
  center: [0.0186, 0.4058, 0.035]
  size: [0.12, 0.26, 0.07]
  rpy: [0.0, 0.0, 1.4499]
- name: container
  center: [0.4456, 0.3209, 0.09]
  size: [0.3, 0.4, 0.18]
  rpy: [0.0, 0.0, 0.637]
human:
  shoulder: [0.0, 0.85, 0.45]
  upper_arm: 0.3
  forearm: 0.27
  hand: 0.19
  radii: [0.05, 0.04, 0.045]
  side: right
  motion: ws01-worker.csv
