# docs/workspaces.md: a hand-written MoveIt planning scene (robowflex's compact YAML), planning frame world;
# the UR5e's base at (0, 0, 0.75).
name: table
robot_model_name: ur5e
world:
  collision_objects:
  - id: table
    primitives:
    - type: box
      dimensions: [1.2, 1.6, 0.04]
    primitive_poses:
    - position: [0.3, 0.0, 0.73]
      orientation: [0, 0, 0, 1]
  - id: crate
    primitives:
    - type: box
      dimensions: [0.12, 0.12, 0.2]
    primitive_poses:
    - position: [0.5, 0.3, 0.85]
      orientation: [0, 0, 0, 1]
  - id: can
    primitives:
    - type: cylinder
      dimensions: [0.2, 0.05]
    primitive_poses:
    - position: [0.55, -0.25, 0.85]
      orientation: [0, 0, 0, 1]
  - id: ball
    primitives:
    - type: sphere
      dimensions: [0.05]
    primitive_poses:
    - position: [0.35, 0.45, 0.8]
      orientation: [0, 0, 0, 1]
  - id: leg0
    primitives:
    - type: box
      dimensions: [0.05, 0.05, 0.71]
    primitive_poses:
    - position: [-0.25, 0.75, 0.355]
      orientation: [0, 0, 0, 1]
  - id: leg1
    primitives:
    - type: box
      dimensions: [0.05, 0.05, 0.71]
    primitive_poses:
    - position: [-0.25, -0.75, 0.355]
      orientation: [0, 0, 0, 1]
  - id: leg2
    primitives:
    - type: box
      dimensions: [0.05, 0.05, 0.71]
    primitive_poses:
    - position: [0.85, 0.75, 0.355]
      orientation: [0, 0, 0, 1]
  - id: leg3
    primitives:
    - type: box
      dimensions: [0.05, 0.05, 0.71]
    primitive_poses:
    - position: [0.85, -0.75, 0.355]
      orientation: [0, 0, 0, 1]
