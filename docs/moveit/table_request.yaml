# docs/workspaces.md: a stow start and a joint goal (tool0 at [0.5, 0.3, 0.28] m in the base frame, its z along [0, 0, -1]).
start_state:
  joint_state:
    name: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint,
      wrist_3_joint]
    position: [0.0, -1.9, 1.6, -1.2, -1.5708, 0.0]
goal_constraints:
- joint_constraints:
  - {joint_name: shoulder_pan_joint, position: -2.8318}
  - {joint_name: shoulder_lift_joint, position: -1.2736}
  - {joint_name: elbow_joint, position: 1.7772}
  - {joint_name: wrist_1_joint, position: -2.0744}
  - {joint_name: wrist_2_joint, position: -1.5708}
  - {joint_name: wrist_3_joint, position: -1.261}
planner_id: RRTConnect
group_name: manipulator
allowed_planning_time: 5.0
