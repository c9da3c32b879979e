# docs/workspaces.md: a stow start and a joint goal (tool0 at [0.58, 0.0, 0.14] m in the base frame, its z along [1, 0, 0]).
start_state:
  joint_state:
    name: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint,
      wrist_3_joint]
    position: [0.0, -1.9, 1.6, -1.2, -1.5708, 0.0]
goal_constraints:
- joint_constraints:
  - {joint_name: shoulder_pan_joint, position: 2.8604}
  - {joint_name: shoulder_lift_joint, position: -0.6333}
  - {joint_name: elbow_joint, position: 1.896}
  - {joint_name: wrist_1_joint, position: 1.879}
  - {joint_name: wrist_2_joint, position: -1.2896}
  - {joint_name: wrist_3_joint, position: 1.5708}
planner_id: RRTConnect
group_name: manipulator
allowed_planning_time: 5.0
