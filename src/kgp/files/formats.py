"""Format tags and key names of every file kgp reads or writes.

The formats themselves are described once, in docs/formats.md; code refers to
the names here so that a renamed key is renamed everywhere.
"""

from __future__ import annotations

# --- workspace YAML -------------------------------------------------------------
WORKSPACE_FORMAT = "kgp-workspace/1"
WORKSPACE_KEYS = ("format", "name", "robot", "base", "obstacles")
BOX_KEYS = ("name", "center", "size", "rpy")
BOX_REQUIRED = ("name", "center", "size")
#: Version 2 adds the optional ``human`` section; a file without one is still written as /1.
WORKSPACE_FORMAT_V2 = "kgp-workspace/2"
WORKSPACE_KEYS_V2 = WORKSPACE_KEYS + ("human",)
HUMAN_KEYS = ("shoulder", "upper_arm", "forearm", "hand", "radii", "side", "motion")
HUMAN_REQUIRED = ("shoulder",)
#: Version 3 adds cylinder and sphere obstacles: an entry of ``obstacles`` may carry ``shape``
#: (absent = box). A workspace holding only boxes is still written as /1 or /2.
WORKSPACE_FORMAT_V3 = "kgp-workspace/3"
#: ... and the optional ``tasks`` list (kgp.world.regions.TaskRegion: where task-like queries put the flange).
WORKSPACE_KEYS_V3 = WORKSPACE_KEYS_V2 + ("tasks",)
OBSTACLE_SHAPES = ("box", "cylinder", "sphere")
#: Keys of each shape's entry in a /3 file (``shape`` may be left out of a box's only).
SHAPE_KEYS = {
    "box": ("name", "shape", "center", "size", "rpy"),
    "cylinder": ("name", "shape", "center", "radius", "length", "rpy"),
    "sphere": ("name", "shape", "center", "radius"),
}
#: Version 4 adds the robot's ``tool`` (a shipped name, a tool file, or the tool's mapping inline) and
#: ``allowed_collisions`` (link pairs not checked, from an SRDF or a MoveIt scene's matrix). A workspace
#: with neither is still written as /1, /2 or /3.
WORKSPACE_FORMAT_V4 = "kgp-workspace/4"
WORKSPACE_KEYS_V4 = WORKSPACE_KEYS_V3 + ("tool", "allowed_collisions")
SHAPE_REQUIRED = {
    "box": ("name", "center", "size"),
    "cylinder": ("name", "shape", "center", "radius", "length"),
    "sphere": ("name", "shape", "center", "radius"),
}

# --- tool YAML (kgp.world.tool) -----------------------------------------------------------
TOOL_FORMAT = "kgp-tool/1"
TOOL_KEYS = ("format", "name", "tcp", "tcp_rpy", "shapes")
#: Keys of each tool shape (in tool0's frame); ``center`` is required.
TOOL_SHAPE_KEYS = {
    "sphere": ("shape", "center", "radius"),
    "capsule": ("shape", "center", "radius", "length", "rpy"),
    "box": ("shape", "center", "size", "rpy"),
    "cylinder": ("shape", "center", "radius", "length", "rpy"),
}

# --- problem YAML (kgp.world.problem) ----------------------------------------------------
#: One planning query: a workspace file (relative to the problem file), a start and a goal.
PROBLEM_FORMAT = "kgp-problem/1"
PROBLEM_KEYS = ("format", "name", "workspace", "start", "goal", "joint_names")
PROBLEM_REQUIRED = ("format", "name", "workspace", "start", "goal")

# --- human motion CSV (kgp.human) --------------------------------------------------
#: The header, exactly; rows are one sample each: time [s], then the 4 joints' x, y, z [m].
MOTION_COLUMNS = ("t",) + tuple(
    f"{joint}_{axis}" for joint in ("shoulder", "elbow", "wrist", "hand") for axis in "xyz"
)

# --- model checkpoint (torch.save dict, loaded with weights_only=True) ------------
MODEL_FORMAT = "kgp-model/1"
CHECKPOINT_KEYS = (
    "format",        # MODEL_FORMAT
    "kgp_version",   # kgp.__version__ that wrote it
    "robot",         # robot model name, e.g. "ur5e"
    "config",        # ModelConfig.to_dict(): arch, hidden, layers, step, robot, feature stats
    "state_dict",    # model parameters (tensors)
    "optimizer",     # optimizer state dict
    "epoch",         # epochs completed (1-based count)
    "train_loss",    # mean training loss of the last epoch
    "val_loss",      # validation loss of the last epoch
    "best_val_loss", # best validation loss so far
    "history",       # list of per-epoch dicts (the rows of train_log.csv)
    "dataset",       # {"path": str, "sha256": str}
    "training",      # TrainConfig.to_dict(): epochs, batch size, lr, seed, ...
    "rng",           # {"torch": ByteTensor, "numpy": {...} as str/int}
    "command",       # the command line that trained it ("" from the library)
    "init",          # {"path": str, "sha256": str} of the --init checkpoint, or None
    "adapted",       # kgp adapt: {"from", "cell", "problems", "epochs", ...}; absent unless adapted
)
CHECKPOINT_REQUIRED = ("format", "robot", "config", "state_dict")
#: ``kgp adapt``'s state file (``<out>.adapt/adapt.json``, kgp.adapt.work).
ADAPT_FORMAT = "kgp-adapt/1"

# --- oracle HDF5 (kgp.oracle.dataset) --------------------------------------------
ORACLE_FORMAT = "kgp-oracle/1"
#: Root attributes; every one but ``created_utc`` and ``kgp_version`` must match to resume a file.
ORACLE_ROOT_ATTRS = (
    "format", "kgp_version", "robot", "planner", "time_limit_s", "simplify", "seed",
    "resolution_rad", "allow_trivial", "created_utc", "checker",  # checker: absent in files made with pybullet only
    "motion_check",  # absent in files made before certified motion checks (they were sampled)
)
ORACLE_WORKSPACES = "workspaces"  # group; one subgroup per workspace
ORACLE_WORKSPACE_YAML = "yaml"  # attr of /workspaces/<name>: the full workspace YAML
ORACLE_WORKSPACE_INDEX = "index"  # attr of /workspaces/<name>: its position in the run (part of the seeds)
ORACLE_PROBLEMS = "problems"  # group of per-problem arrays, all of length P
#: Every array of /problems, in the order they are written: how it is stored ("text": UTF-8
#: strings, "int": int64, "float": float64) and its shape after the problem axis (P, ...).
ORACLE_PROBLEM_ARRAYS = {
    "workspace": ("text", ()), "split": ("text", ()), "status": ("text", ()),
    "index": ("int", ()), "seed": ("int", ()),
    "start": ("float", (6,)), "goal": ("float", (6,)),
    "planning_time_s": ("float", ()), "cost_ee_m": ("float", ()), "cost_joint_rad": ("float", ()),
}
ORACLE_PROBLEM_KEYS = tuple(ORACLE_PROBLEM_ARRAYS)
ORACLE_HUMAN = "human"  # optional /problems/human (P, 4, 3): the worker's arm joints of each problem [m]
ORACLE_HUMAN_TIME = "human_time_s"  # optional /problems/human_time_s (P,): the motion time of that pose [s]
ORACLE_HUMAN_ARRAYS = {ORACLE_HUMAN: ("float", (4, 3)), ORACLE_HUMAN_TIME: ("float", ())}
#: Optional group /human: the motion the arm poses were sampled from (a run with ``--motion``).
ORACLE_MOTION = "human"
ORACLE_MOTION_TIMES = "times"  # /human/times (T,) [s]
ORACLE_MOTION_JOINTS = "joints"  # /human/joints (T, 4, 3) [m]
ORACLE_MOTION_SOURCE = "source"  # attr of /human: the motion CSV as given on the command line
ORACLE_MOTION_SHA256 = "sha256"  # attr of /human: motion_sha256 of times and joints; resuming needs the same
ORACLE_PATHS = "paths"  # group: offsets (P+1,) int64, waypoints (W, 6) float64 [rad]
ORACLE_PATH_KEYS = ("offsets", "waypoints")
#: First line of ``<out>.journal`` carries this tag; later lines are one finished problem each.
ORACLE_JOURNAL_FORMAT = "kgp-oracle-journal/1"
#: A DAgger round's output (kgp.dagger) adds the optional /problems/round (P,) int64 (0 for the oracle's
#: own problems, r for round r's labels) and the root attribute ``rounds`` (JSON: one entry per round).
ORACLE_ROUND = "round"
ORACLE_ROUNDS = "rounds"

# --- path JSON --------------------------------------------------------------------
PATH_FORMAT = "kgp-path/1"

# --- benchmark outputs (kgp.bench) -------------------------------------------------
#: First line of ``<out>/runs.jsonl`` (the resumable journal); later lines are one finished problem each.
BENCH_JOURNAL_FORMAT = "kgp-bench-journal/1"
#: Tag of ``summary.json``.
BENCH_SUMMARY_FORMAT = "kgp-bench-summary/1"
#: Columns of ``runs.csv``, in order: one row per planner row x problem.
BENCH_RUN_COLUMNS = (
    "planner", "base_planner", "margin", "workspace", "problem", "success", "status",
    "planning_time_s", "ee_path_length_m", "joint_path_length_rad", "collision_checks",
    "network_calls", "attempts", "waypoints", "reference_cost_m", "reference_source",
    "target_cost_m", "reason",
)

# --- simulated execution among the worker's arm (kgp.simulate) ------------------------
#: Tag of the episode JSON written by ``kgp simulate --out``.
EPISODE_FORMAT = "kgp-episode/1"
#: Tag of ``summary.json`` of ``kgp bench --dynamic``.
DYNAMIC_SUMMARY_FORMAT = "kgp-bench-dynamic-summary/1"
#: Columns of ``runs.csv`` of ``kgp bench --dynamic``: one row per planner row x episode.
DYNAMIC_RUN_COLUMNS = (
    "planner", "base_planner", "replan", "workspace", "episode", "t0_s", "success", "status",
    "time_to_goal_s", "contacts", "contacts_moving", "contacts_holding", "first_contact_s", "replans", "replans_solved",
    "initial_plan_s",
    "replan_latency_median_s", "replan_latency_max_s", "path_cost_m", "joint_path_rad", "wall_s", "reason",
    "prediction", "min_separation_m", "ways_out", "cornered",
)
#: Fields of each line of a streamed arm (``kgp simulate --stream -``, JSON lines): the motion CSV's columns.
STREAM_FIELDS = MOTION_COLUMNS
#: Columns of ``replans.csv``: one row per planner call made during execution.
DYNAMIC_REPLAN_COLUMNS = ("planner", "episode", "time_s", "latency_s", "success", "scope")

# --- timed trajectories (kgp.trajectory) ----------------------------------------------
#: Tag of the trajectory JSON (the layout of ROS trajectory_msgs/JointTrajectory plus this tag).
TRAJECTORY_FORMAT = "kgp-trajectory/1"
#: The trajectory CSV header, exactly: time [s], positions [rad], velocities [rad/s], accelerations [rad/s^2].
TRAJECTORY_COLUMNS = ("t",) + tuple(f"{kind}{i}" for kind in ("q", "dq", "ddq") for i in range(1, 7))
#: ``--format`` values of ``kgp trajectory``, and the file suffixes that choose them.
TRAJECTORY_SUFFIXES = {".csv": "csv", ".json": "json", ".script": "urscript", ".urscript": "urscript"}

# --- batch planning (kgp plan --queries, kgp.planner.batch) ----------------------------------
#: The queries CSV header, exactly: one query per row, its start then its goal [rad] (degrees with --degrees).
QUERY_COLUMNS = tuple(f"{end}_q{i}" for end in ("start", "goal") for i in range(1, 7))
#: Tag of the results file (JSON lines: a header line, then one kgp-path/1 document per query, with its ``row``).
PLANS_FORMAT = "kgp-plans/1"
