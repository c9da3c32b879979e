# tests/assets/moveit/cell_scene.yaml again, hand-written in the compact YAML of robowflex's serializer
# (robowflex_library/src/yaml.cpp; MotionBenchMaker's problem sets are written in it): points,
# vectors and quaternions are flow lists ([x, y, z], [x, y, z, w]); a header is written only for a
# frame other than world; ADD operations, empty fields and default values are left out; primitive
# types are names. One primitive pose keeps the message's mapping form: a file may mix the two.
# Imported with the same --base, it must give the same workspace (tests/test_moveit.py).
name: cell
robot_model_name: ur5
fixed_frame_transforms:
  - child_frame_id: world
    transform:
      translation: [0, 0, 0]
      rotation: [0, 0, 0, 1]
  - child_frame_id: cell
    transform:
      translation: [1.2, 0.0, 0.7]
      rotation: [0.0, 0.0, -0.198669330795, 0.980066577841]
robot_state:
  joint_state:
    name: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint, finger_joint]
    position: [0.0, -1.9, 1.6, -1.2, -1.5708, 0.0, 0.04]
  multi_dof_joint_state:
    joint_names: [virtual_joint]
    transforms: [{translation: [0, 0, 0], rotation: [0, 0, 0, 1]}]
    twist: []
    wrench: []
allowed_collision_matrix:
  entry_names: [table]
  entry_values:
    - [false]
world:
  collision_objects:
    - id: table
      pose:
        position: [0, 0, 0]
        orientation: [0, 0, 0, 1]
      primitives:
        - type: box
          dimensions: [1.6, 1.6, 0.05]
      primitive_poses:
        - position: [1.0, 0.5, 0.70]
          orientation: [0.0, 0.0, 0.0, 1.0]
    - id: fixture
      pose:
        position: [0.55, 0.85, 0.95]
        orientation: [0.0, 0.0, 0.295520206661, 0.955336489126]
      primitives:
        - type: box
          dimensions: [0.1, 0.2, 0.3]
        - type: cylinder
          dimensions: [0.3, 0.05]
        - type: sphere
          dimensions: [0.06]
      primitive_poses:
        - position: [0.0, 0.0, 0.0]
          orientation: [0.143572175027, 0.106020511062, 0.03427079855, 0.983347443256]
        - position: {x: 0.15, y: 0.0, z: 0.0}
          orientation: {x: 0.707106781187, y: 0.0, z: 0.0, w: 0.707106781187}
        - position: [0.0, 0.2, 0.1]
          orientation: [0, 0, 0, 1]
    - header:
        frame_id: cell
      id: post
      pose:
        position: [0.0, 0.0, 0.35]
        orientation: [0.0, 0.124674733385, 0.0, 0.992197667229]
      primitives:
        - type: cylinder
          dimensions: [0.5, 0.04]
      primitive_poses:
        - position: [0, 0, 0]
          orientation: [0, 0, 0, 1]
    - id: ball
      pose:
        position: [1.3, 0.9, 1.2]
        orientation: [0, 0, 0, 0]
      primitives:
        - type: sphere
          dimensions: [0.08]
      primitive_poses:
        - position: [0, 0, 0]
          orientation: [0, 0, 0, 1]
    - id: 'bin #2'
      pose:
        position: [0.6, 0.2, 1.35]
        orientation: [-0.10566871684, 0.69916673425, 0.10566871684, 0.69916673425]
      primitives:
        - type: box
          dimensions: [0.02, 0.5, 0.3]
      primitive_poses:
        - position: [0, 0, 0]
          orientation: [0, 0, 0, 1]
