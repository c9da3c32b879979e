"""Exact, batched collision geometry: capsules and cylinders of a robot read from its URDF,
oriented boxes, and the worker's arm capsules (numba kernels).

- :mod:`kgp.geometry.urdf`: the robot model (kinematic tree, collision shapes) from a URDF.
- :mod:`kgp.geometry.primitives`: exact segment-box, segment-segment, segment-cylinder distances.
- :mod:`kgp.geometry.kernels`: batched validity of configurations and motions.
- :mod:`kgp.geometry.advancement`: motions proved free by conservative advancement.
- :mod:`kgp.geometry.scene`: :class:`Scene`, the packed robot + obstacles the ``fast`` checker holds.
- :mod:`kgp.geometry.base`: how deep a box cuts into the robot's static base shapes.
"""

import os

# Idle OpenMP threads sleep instead of spinning: with spinning threads a parallel kernel on a
# machine shared with other processes ran 13x slower than on one thread (docs/collision.md).
# Read when numba's OpenMP pool starts, so it must be set before the first parallel call.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from kgp.geometry.scene import Contact, Scene  # after the OpenMP setting
from kgp.geometry.urdf import RobotModel, parse_urdf, read_urdf

__all__ = ["Contact", "RobotModel", "Scene", "parse_urdf", "read_urdf"]
