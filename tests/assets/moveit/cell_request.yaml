# A hand-written moveit_msgs/MotionPlanRequest for cell_scene.yaml. Its start_state is a diff
# (MoveIt's default): the joints it lists replace the scene's robot_state, the others come from
# there; finger_joint is the gripper's and is ignored. One joint goal, behind the post: the
# straight motion there collides.
workspace_parameters:
  header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: world}
  min_corner: {x: -1.0, y: -1.0, z: -1.0}
  max_corner: {x: 1.0, y: 1.0, z: 1.0}
start_state:
  joint_state:
    header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: world}
    name: [shoulder_pan_joint, finger_joint]
    position: [1.2, 0.0]
    velocity: []
    effort: []
  attached_collision_objects: []
  is_diff: true
goal_constraints:
  - name: ''
    joint_constraints:
      - {joint_name: shoulder_pan_joint, position: -2.8, tolerance_above: 0.0001, tolerance_below: 0.0001, weight: 1.0}
      - {joint_name: shoulder_lift_joint, position: -1.2, tolerance_above: 0.0001, tolerance_below: 0.0001, weight: 1.0}
      - {joint_name: elbow_joint, position: 1.6, tolerance_above: 0.0001, tolerance_below: 0.0001, weight: 1.0}
      - {joint_name: wrist_1_joint, position: -1.2, tolerance_above: 0.0001, tolerance_below: 0.0001, weight: 1.0}
      - {joint_name: wrist_2_joint, position: -1.5708, tolerance_above: 0.0001, tolerance_below: 0.0001, weight: 1.0}
      - {joint_name: wrist_3_joint, position: 0.5, tolerance_above: 0.0001, tolerance_below: 0.0001, weight: 1.0}
      - {joint_name: finger_joint, position: 0.0, tolerance_above: 0.0001, tolerance_below: 0.0001, weight: 1.0}
    position_constraints: []
    orientation_constraints: []
    visibility_constraints: []
path_constraints: {name: '', joint_constraints: [], position_constraints: [], orientation_constraints: [], visibility_constraints: []}
trajectory_constraints: {constraints: []}
planner_id: RRTConnect
group_name: manipulator
num_planning_attempts: 1
allowed_planning_time: 5.0
max_velocity_scaling_factor: 1.0
max_acceleration_scaling_factor: 1.0
