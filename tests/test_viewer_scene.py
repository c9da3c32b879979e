"""kgp.viewer.scene (what kgp view draws), checked without a browser."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.robot import UR5E
from kgp.scenes import make_workspace
from kgp.viewer.scene import RobotShapes, capsule_mesh, clearances, timed_path, z_to


def rotate(wxyz: np.ndarray, v: np.ndarray) -> np.ndarray:
    w, x, y, z = wxyz
    u = np.array([x, y, z])
    return v + 2 * np.cross(u, np.cross(u, v) + w * v)


def test_z_to_turns_z_onto_the_vector(rng):
    for v in list(rng.normal(size=(20, 3))) + [np.array([0, 0, -1.0]), np.array([0, 0, 2.0])]:
        q = z_to(v)
        assert np.linalg.norm(q) == pytest.approx(1.0)
        assert np.allclose(rotate(q, np.array([0, 0, 1.0])), v / np.linalg.norm(v), atol=1e-9)


def test_a_capsule_mesh_lies_on_its_capsule():
    vertices, faces = capsule_mesh(0.05, 0.3)
    axis = np.clip(vertices[:, 2], -0.15, 0.15)
    distance = np.linalg.norm(vertices - np.c_[np.zeros((len(vertices), 2)), axis], axis=1)
    assert np.allclose(distance, 0.05)
    assert faces.min() == 0 and faces.max() == len(vertices) - 1


def test_capsule_poses_follow_the_checker():
    workspace = make_workspace("disassembly", 0)
    shapes = RobotShapes(workspace)
    q = np.array([0.3, -1.2, 1.1, -0.5, 0.4, 0.2])
    centres, orientations = shapes.poses(q)
    ends = shapes._scene.segments(q)
    for centre, wxyz, (_start, b), length in zip(centres, orientations, ends, shapes.lengths):
        tip = centre + rotate(wxyz, np.array([0, 0, length / 2]))
        assert np.allclose(tip, b, atol=1e-9)


def test_a_timed_path_passes_its_waypoints_in_order():
    waypoints = np.array([[0, -1.6, 1.4, -1.2, -1.57, 0], [1.0, -1.2, 1.0, -1.4, -1.57, 0], [1.2, -1.0, 1.0, -1.4, -1.0, 0]])
    motion = timed_path(waypoints, UR5E)
    assert np.all(np.diff(motion.times) > 0) and motion.times[0] == 0
    assert np.all(np.diff(motion.waypoint_times) > 0)
    for q, t in zip(waypoints, motion.waypoint_times):
        assert np.allclose(motion.at(t), q, atol=1e-6)


def test_clearance_names_an_obstacle():
    workspace = make_workspace("disassembly", 0)
    nearest = clearances(RobotShapes(workspace), np.array([[0, -1.6, 1.4, -1.2, -1.57, 0]]))[0]
    assert nearest.distance > 0 and nearest.other in {o.name for o in workspace.obstacles}
    assert "mm (" in nearest.text()


def test_load_motion_reads_a_path_and_a_trajectory_csv(tmp_path):
    import json

    from kgp.files.formats import PATH_FORMAT, TRAJECTORY_COLUMNS
    from kgp.viewer.scene import load_motion

    workspace = make_workspace("disassembly", 0)
    rows = [[0, -1.6, 1.4, -1.2, -1.57, 0], [1.0, -1.2, 1.0, -1.4, -1.57, 0]]
    path = tmp_path / "path.json"
    path.write_text(json.dumps({"format": PATH_FORMAT, "waypoints": rows}))
    motion = load_motion(path, workspace)
    assert np.allclose(motion.states[0], rows[0]) and np.allclose(motion.states[-1], rows[1]) and len(motion.waypoints) == 2
    table = tmp_path / "t.csv"
    start, end = np.asarray(rows[0], dtype=float), np.asarray(rows[1], dtype=float)
    samples = [[t, *(start + (t - 0.5) * (end - start)), *[0.0] * 12] for t in (0.5, 1.0, 1.5)]  # t, q, dq, ddq
    lines = [",".join(TRAJECTORY_COLUMNS)] + [",".join(map(str, sample)) for sample in samples]
    table.write_text("\n".join(lines) + "\n")
    played = load_motion(table, workspace)
    assert np.allclose(played.times, [0.0, 0.5, 1.0]) and played.states.shape == (3, 6)
