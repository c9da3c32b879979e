# docs/workspaces.md: a stow start and a joint goal (tool0 at [0.72, 0.0, 0.2] m in the base frame, its z along [1, 0, 0]).
start_state:
  joint_state:
    name: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint,
      wrist_3_joint]
    position: [0.0, -1.9, 1.6, -1.2, -1.5708, 0.0]
goal_constraints:
- joint_constraints:
  - {joint_name: shoulder_pan_joint, position: 2.925}
  - {joint_name: shoulder_lift_joint, position: -0.8962}
  - {joint_name: elbow_joint, position: 1.4157}
  - {joint_name: wrist_1_joint, position: -0.5195}
  - {joint_name: wrist_2_joint, position: 1.3542}
  - {joint_name: wrist_3_joint, position: -1.5708}
planner_id: RRTConnect
group_name: manipulator
allowed_planning_time: 5.0
