"""The human worker's arm: its motion over time, a synthesiser, and its pybullet bodies.

The arm itself is a value, :class:`kgp.world.arm.HumanArm` (shoulder, segment lengths, capsule
radii), that a workspace holds. This package does the rest, one responsibility a module,
each importing only those above it:

- :mod:`kgp.human.motion`: :class:`HumanMotion` (joints (T, 4, 3) [m] at times (T,) [s],
  :meth:`~HumanMotion.at` any time) and its CSV file (docs/formats.md, "Human motion (CSV)");
- :mod:`kgp.human.poses`: arm poses that put the hand at a point, the minimum-jerk profile;
- :mod:`kgp.human.synthesis`: :func:`synthesize_motion`, :func:`default_arm`;
- :mod:`kgp.human.bodies`: :func:`add_arm` / :func:`set_arm_pose`, the capsules in a pybullet client;
- :mod:`kgp.human.loader`: :func:`load_scene_with_arm`, a workspace file with its arm and motion.

Everything is importable from ``kgp.human`` too, as it was when this was one module.
"""

from kgp.human.bodies import add_arm, set_arm_pose
from kgp.human.loader import load_scene_with_arm
from kgp.human.motion import HumanMotion, read_motion_csv, segment_lengths, write_motion_csv
from kgp.human.poses import arm_poses, minimum_jerk
from kgp.human.synthesis import MIN_RATE, default_arm, synthesize_motion, table_top
from kgp.world.arm import JOINTS, LENGTH_RANGE, RADIUS_RANGE, SEGMENTS, SIDES, HumanArm

__all__ = [
    "JOINTS", "LENGTH_RANGE", "MIN_RATE", "RADIUS_RANGE", "SEGMENTS", "SIDES", "HumanArm", "HumanMotion", "add_arm",
    "arm_poses", "default_arm", "load_scene_with_arm", "minimum_jerk", "read_motion_csv", "segment_lengths",
    "set_arm_pose", "synthesize_motion", "table_top", "write_motion_csv",
]
