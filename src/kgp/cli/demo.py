"""``kgp demo``: the shipped model against RRT on a few random queries, and a GIF."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from kgp.cli._common import Force, Seed, console, err_console, refuse_overwrite
from kgp.cli._tables import Rows, print_rows


def demo(
    out: Annotated[Path, typer.Option("--out", help="Folder for the GIF and the path files.")] = Path("."),
    queries: Annotated[int, typer.Option("--queries", min=1, max=200, help="Random queries per workspace.")] = 5,
    workspaces: Annotated[int, typer.Option("--workspaces", min=1, max=15, help="How many shipped workspaces (training ones first, then unseen).")] = 2,
    model: Annotated[Path | None, typer.Option("--model", help="Model checkpoint (default: the shipped one).")] = None,
    time_limit: Annotated[float, typer.Option("--time", min=0.01, help="Per-query limit [s].")] = 2.0,
    seed: Seed = 0,
    force: Force = False,
) -> None:
    """Plan random queries with kg-b, kg-hybrid and RRT on shipped workspaces; compare; render one."""
    from importlib import resources

    from kgp.collision import CollisionChecker
    from kgp.pictures.render import render_path
    from kgp.planner.models import resolve_model
    from kgp.planner.pathfile import write_path
    from kgp.planner.queries import random_query
    from kgp.planner.registry import make_planner
    from kgp.planner.warm import warm_up
    from kgp.sampling.reachability import Roadmap, RoadmapConfig
    from kgp.world.workspace import load_workspace

    for name in ("kgp-demo.gif", "kgp-demo.json", "kgp-demo-trajectory.csv"):  # before any planning, not after it
        refuse_overwrite(out / name, force)
    folder = resources.files("kgp") / "assets" / "workspaces"
    files = sorted((folder / "train").iterdir(), key=lambda p: p.name) + sorted((folder / "unseen").iterdir(), key=lambda p: p.name)
    files = [Path(str(f)) for f in files if f.name.endswith(".yaml")][:workspaces]
    network = resolve_model(model, load_workspace(files[0]).robot)  # the shipped cells' robot
    names = ("kg-b", "kg-hybrid", "rrt")
    planners = {name: make_planner(name, model=network) for name in names}
    results: dict[str, list] = {name: [] for name in names}
    best = None
    rng = np.random.default_rng(seed)
    for path in files:
        scene = load_workspace(path)
        with CollisionChecker(scene) as checker:
            warm_up(checker, network)  # no query's limit spent compiling kernels (a fresh install's first run)
            roadmap = Roadmap(checker, RoadmapConfig(nodes=600, seed=seed))
            for _ in range(queries):
                start, goal = random_query(checker, rng, roadmap=roadmap)
                for name, planner in planners.items():
                    result = planner.plan(checker, start, goal, time_limit=time_limit, seed=seed)
                    results[name].append(result)
                    # render a kg-b motion if there is one, else kg-hybrid's; the longest of them
                    rank = {"kg-b": 2, "kg-hybrid": 1}.get(name, 0)
                    if rank and result.success and (best is None or (rank, len(result.waypoints)) > (best[0], len(best[2].waypoints))):
                        best = (rank, scene, result, start, goal)
        err_console.print(f"planned {queries} queries on {scene.name}")
    table = Rows(f"{queries * len(files)} random queries on {', '.join(f.stem for f in files)}",
                 ("planner", "success", "median time (ms)", "mean flange path (m)"))
    for name in names:
        done = [r for r in results[name] if r.success]
        table.add_row(
            name,
            f"{len(done)}/{len(results[name])}",
            f"{np.median([r.planning_time_s for r in results[name]]) * 1000:.1f}",
            f"{np.mean([r.ee_path_length_m for r in done]):.3f}" if done else "-",
        )
    print_rows(table)
    out.mkdir(parents=True, exist_ok=True)
    if best is not None:
        _, scene, result, start, goal = best
        gif = out / "kgp-demo.gif"
        from kgp.files.atomic import staged_outputs
        from kgp.robot import get_robot
        from kgp.trajectory import Checked, Limits, time_parameterise, write_trajectory

        with staged_outputs([gif, out / "kgp-demo.json", out / "kgp-demo-trajectory.csv"]) as staged:  # all or none
            render_path(scene, result.waypoints, staged[0])
            write_path(staged[1], result, scene.name, start, goal, robot=scene.robot)  # shipped: found by name
            timed = time_parameterise(result.waypoints, Limits.of(get_robot(scene.robot)))  # 500 Hz: what a controller runs
            write_trajectory(staged[2], timed, "csv", checked=Checked(scene.robot, scene.name))
        console.print(f"wrote {gif} ({result.planner} on {scene.name}), {out / 'kgp-demo.json'} and "
                      f"{out / 'kgp-demo-trajectory.csv'} ({timed.duration_s:.2f} s at 500 Hz)")
