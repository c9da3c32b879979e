# docs/workspaces.md: a hand-written MoveIt planning scene (robowflex's compact YAML), planning frame world;
# the UR5e's base at (0, 0, 0.8).
name: tall_shelf
robot_model_name: ur5e
world:
  collision_objects:
  - id: floor
    primitives:
    - type: box
      dimensions: [3.0, 3.0, 0.02]
    primitive_poses:
    - position: [0, 0, -0.01]
      orientation: [0, 0, 0, 1]
  - id: pedestal
    primitives:
    - type: box
      dimensions: [0.3, 0.3, 0.8]
    primitive_poses:
    - position: [0, 0, 0.4]
      orientation: [0, 0, 0, 1]
  - id: board0
    primitives:
    - type: box
      dimensions: [0.4, 0.9, 0.02]
    primitive_poses:
    - position: [0.8, 0.0, 0.01]
      orientation: [0, 0, 0, 1]
  - id: board1
    primitives:
    - type: box
      dimensions: [0.4, 0.9, 0.02]
    primitive_poses:
    - position: [0.8, 0.0, 0.41]
      orientation: [0, 0, 0, 1]
  - id: board2
    primitives:
    - type: box
      dimensions: [0.4, 0.9, 0.02]
    primitive_poses:
    - position: [0.8, 0.0, 0.81]
      orientation: [0, 0, 0, 1]
  - id: board3
    primitives:
    - type: box
      dimensions: [0.4, 0.9, 0.02]
    primitive_poses:
    - position: [0.8, 0.0, 1.21]
      orientation: [0, 0, 0, 1]
  - id: board4
    primitives:
    - type: box
      dimensions: [0.4, 0.9, 0.02]
    primitive_poses:
    - position: [0.8, 0.0, 1.61]
      orientation: [0, 0, 0, 1]
  - id: board5
    primitives:
    - type: box
      dimensions: [0.4, 0.9, 0.02]
    primitive_poses:
    - position: [0.8, 0.0, 2.01]
      orientation: [0, 0, 0, 1]
  - id: side_left
    primitives:
    - type: box
      dimensions: [0.4, 0.02, 2.02]
    primitive_poses:
    - position: [0.8, 0.46, 1.01]
      orientation: [0, 0, 0, 1]
  - id: side_right
    primitives:
    - type: box
      dimensions: [0.4, 0.02, 2.02]
    primitive_poses:
    - position: [0.8, -0.46, 1.01]
      orientation: [0, 0, 0, 1]
  - id: back
    primitives:
    - type: box
      dimensions: [0.02, 0.94, 2.02]
    primitive_poses:
    - position: [1.01, 0.0, 1.01]
      orientation: [0, 0, 0, 1]
