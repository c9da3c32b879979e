# tests/assets/moveit/cell_request.yaml again, hand-written in robowflex's compact YAML (see
# cell_scene_compact.yaml): corners as lists, no headers for world, joint states as flow lists.
workspace_parameters:
  min_corner: [-1.0, -1.0, -1.0]
  max_corner: [1.0, 1.0, 1.0]
start_state:
  joint_state:
    name: [shoulder_pan_joint, finger_joint]
    position: [1.2, 0.0]
  is_diff: true
goal_constraints:
  - joint_constraints:
      - {joint_name: shoulder_pan_joint, position: -2.8, tolerance_above: 0.0001, tolerance_below: 0.0001}
      - {joint_name: shoulder_lift_joint, position: -1.2, tolerance_above: 0.0001, tolerance_below: 0.0001}
      - {joint_name: elbow_joint, position: 1.6}
      - {joint_name: wrist_1_joint, position: -1.2}
      - {joint_name: wrist_2_joint, position: -1.5708}
      - {joint_name: wrist_3_joint, position: 0.5}
      - {joint_name: finger_joint, position: 0.0}
planner_id: RRTConnect
group_name: manipulator
num_planning_attempts: 1
allowed_planning_time: 5.0
