"""The values a robot cell is made of, validated where they are built: rotations, obstacles (boxes,
cylinders, spheres), task regions, the tool on the flange, the worker's arm, the workspace that holds
them (workspace YAML) and a problem (a query as a file, problem YAML).
"""
