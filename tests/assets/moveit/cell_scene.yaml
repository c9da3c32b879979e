# A hand-written moveit_msgs/PlanningScene in the layout `rostopic echo` prints (MoveIt 1 Noetic /
# MoveIt 2: collision objects carry an object pose). Planning frame: world. The UR5 stands on a
# pedestal at (1.0, 0.5, 0.75), turned 2.5 rad about z and tilted 0.05 rad about x:
#   --base 1.0,0.5,0.75,0.007882237934,0.023722144247,0.948688077107,0.315223829289
# Read by tests/test_moveit.py; every object is there to test one rule of the importer.
name: cell
robot_model_name: ur5
fixed_frame_transforms:
  - header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: /world}
    child_frame_id: world
    transform:
      translation: {x: 0.0, y: 0.0, z: 0.0}
      rotation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
  - header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: world}
    child_frame_id: cell
    transform:
      translation: {x: 1.2, y: 0.0, z: 0.7}
      rotation: {x: 0.0, y: 0.0, z: -0.198669330795, w: 0.980066577841}
robot_state:
  joint_state:
    header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: world}
    name: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint, finger_joint]
    position: [0.0, -1.9, 1.6, -1.2, -1.5708, 0.0, 0.04]
    velocity: []
    effort: []
  multi_dof_joint_state:
    header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: world}
    joint_names: []
    transforms: []
    twist: []
    wrench: []
  attached_collision_objects: []
  is_diff: false
world:
  collision_objects:
    # MoveIt before Noetic: no object pose, the primitive pose is in the header frame
    - header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: world}
      id: table
      type: {key: '', db: ''}
      primitives:
        - type: 1
          dimensions: [1.6, 1.6, 0.05]
      primitive_poses:
        - position: {x: 1.0, y: 0.5, z: 0.70}
          orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      meshes: []
      mesh_poses: []
      planes: []
      plane_poses: []
      subframe_names: []
      subframe_poses: []
      operation: 0
    # three primitives composed with a turned object pose: fixture.0 (box), .1 (cylinder), .2 (sphere)
    - header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: world}
      pose:
        position: {x: 0.55, y: 0.85, z: 0.95}
        orientation: {x: 0.0, y: 0.0, z: 0.295520206661, w: 0.955336489126}
      id: fixture
      type: {key: '', db: ''}
      primitives:
        - type: 1
          dimensions: [0.1, 0.2, 0.3]
        - type: 3
          dimensions: [0.3, 0.05]
        - type: 2
          dimensions: [0.06]
      primitive_poses:
        - position: {x: 0.0, y: 0.0, z: 0.0}
          orientation: {x: 0.143572175027, y: 0.106020511062, z: 0.03427079855, w: 0.983347443256}
        - position: {x: 0.15, y: 0.0, z: 0.0}
          orientation: {x: 0.707106781187, y: 0.0, z: 0.0, w: 0.707106781187}
        - position: {x: 0.0, y: 0.2, z: 0.1}
          orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      meshes: []
      mesh_poses: []
      planes: []
      plane_poses: []
      subframe_names: []
      subframe_poses: []
      operation: 0
    # in a fixed frame (fixed_frame_transforms' "cell"), tilted 0.25 rad about y
    - header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: cell}
      pose:
        position: {x: 0.0, y: 0.0, z: 0.35}
        orientation: {x: 0.0, y: 0.124674733385, z: 0.0, w: 0.992197667229}
      id: post
      primitives:
        - type: 3
          dimensions: [0.5, 0.04]
      primitive_poses:
        - position: {x: 0.0, y: 0.0, z: 0.0}
          orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      meshes: []
      planes: []
      operation: 0
    # an unset ROS 1 orientation (all zeros) is the identity, as in MoveIt
    - header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: world}
      pose:
        position: {x: 1.3, y: 0.9, z: 1.2}
        orientation: {x: 0.0, y: 0.0, z: 0.0, w: 0.0}
      id: ball
      primitives:
        - type: 2
          dimensions: [0.08]
      primitive_poses:
        - position: {x: 0.0, y: 0.0, z: 0.0}
          orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      operation: 0
    # a name outside kgp's rule (sanitised to bin__2) and a pose at gimbal lock (pitch pi/2)
    - header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: world}
      pose:
        position: {x: 0.6, y: 0.2, z: 1.35}
        orientation: {x: -0.10566871684, y: 0.69916673425, z: 0.10566871684, w: 0.69916673425}
      id: 'bin #2'
      primitives:
        - type: box
          dimensions: [0.02, 0.5, 0.3]
      primitive_poses:
        - position: {x: 0.0, y: 0.0, z: 0.0}
          orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
      operation: 0
  octomap:
    header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: world}
    origin:
      position: {x: 0.0, y: 0.0, z: 0.0}
      orientation: {x: 0.0, y: 0.0, z: 0.0, w: 1.0}
    octomap:
      header: {seq: 0, stamp: {secs: 0, nsecs: 0}, frame_id: ''}
      binary: false
      id: ''
      resolution: 0.0
      data: []
is_diff: false
