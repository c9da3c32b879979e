"""Pictures of a workspace and the robot: where the camera stands (:mod:`~kgp.pictures.camera`, numpy)
and pybullet's offscreen renderer (:mod:`~kgp.pictures.render`).
"""
