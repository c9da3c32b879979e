# docs/workspaces.md: a hand-written MoveIt planning scene (robowflex's compact YAML), planning frame world;
# the UR5e's base at (0, 0, 0.8).
name: cage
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
  - id: table
    primitives:
    - type: box
      dimensions: [0.7, 1.2, 0.04]
    primitive_poses:
    - position: [0.7, 0.0, 0.68]
      orientation: [0, 0, 0, 1]
  - id: roof
    primitives:
    - type: box
      dimensions: [0.5, 0.6, 0.02]
    primitive_poses:
    - position: [0.7, 0, 1.15]
      orientation: [0, 0, 0, 1]
  - id: back
    primitives:
    - type: box
      dimensions: [0.02, 0.6, 0.45]
    primitive_poses:
    - position: [0.95, 0, 0.925]
      orientation: [0, 0, 0, 1]
  - id: side_left
    primitives:
    - type: box
      dimensions: [0.5, 0.02, 0.45]
    primitive_poses:
    - position: [0.7, 0.3, 0.925]
      orientation: [0, 0, 0, 1]
  - id: side_right
    primitives:
    - type: box
      dimensions: [0.5, 0.02, 0.45]
    primitive_poses:
    - position: [0.7, -0.3, 0.925]
      orientation: [0, 0, 0, 1]
  - id: sill
    primitives:
    - type: box
      dimensions: [0.02, 0.6, 0.08]
    primitive_poses:
    - position: [0.45, 0, 0.74]
      orientation: [0, 0, 0, 1]
  - id: lintel
    primitives:
    - type: box
      dimensions: [0.02, 0.6, 0.1]
    primitive_poses:
    - position: [0.45, 0, 1.1]
      orientation: [0, 0, 0, 1]
