format: kgp-workspace/1
name: ws06
robot: ur5e
base: [0.0, 0.0, 0.0]
obstacles:
- name: table
  center: [0.55, 0.0, -0.03]
  size: [1.4, 1.6, 0.06]
- name: desktop
  center: [0.4074, -0.3754, 0.21]
  size: [0.42, 0.2, 0.42]
  rpy: [0.0, 0.0, -0.8201]
- name: monitor
  center: [0.6379, 0.2162, 0.24]
  size: [0.1, 0.55, 0.48]
  rpy: [0.0, 0.0, 0.159]
- name: screwdriver_box
  center: [0.0275, -0.5782, 0.035]
  size: [0.12, 0.26, 0.07]
  rpy: [0.0, 0.0, -1.6025]
- name: container
  center: [0.1018, 0.5028, 0.09]
  size: [0.3, 0.4, 0.18]
  rpy: [0.0, 0.0, 1.462]
