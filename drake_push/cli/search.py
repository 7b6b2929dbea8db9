"""``drake-push search solve PROBLEM.json [--algorithm NAME|all] [--seed S] [--json]``.

Input (see ``diagrams/search/README.md``)::

    {"objects": {"A": {"time": 2.0, "blocked_by": ["B"]}, "B": {"time": 1.0}},
     "volumes": [{"occluders": ["A", "B"], "volume": 0.5}, {"occluders": ["B"], "volume": 0.2}]}

Output (``--json``)::

    {"algorithms": {"astar": {"order": ["B", "A"], "expected_time": 2.0, "planning_time_s": 0.001}}}

A planner that gives up (A* past its limits) reports ``"order": null,
"expected_time": null`` and a ``"failure"`` string; the exit code stays 0.
"""

from __future__ import annotations

import argparse
import json

from drake_push.cli.common import Command, add_json_flag, add_seed, emit, float_in, int_in
from drake_push.core.errors import InputError
from drake_push.core.paths import camera_image_dir, output_dir, output_path, write_text_atomically
from drake_push.viz.tables import format_table


def _add_solve_arguments(parser: argparse.ArgumentParser) -> None:
    from drake_push.planning.search.astar import (  # loaded on use: keeps the CLI start-up fast
        MAX_OBJECTS,
        AStarLimits,
    )
    from drake_push.planning.search.planners import ALGORITHMS  # loaded on use: keeps the CLI start-up fast
    parser.add_argument("problem", help="problem JSON file (objects, blocked_by, volumes)")
    parser.add_argument("--algorithm", default="all",
                        help=f"planner: {', '.join(ALGORITHMS)} or all (default %(default)s)")
    add_seed(parser)
    add_json_flag(parser)
    defaults = AStarLimits()
    parser.add_argument("--max-objects", type=int_in(1, MAX_OBJECTS),
                        default=defaults.max_objects,
                        help=f"A* gives up on more objects than this, 1 to {MAX_OBJECTS} (its states are"
                             " 64-bit masks; default %(default)s)")
    parser.add_argument("--max-states", type=int_in(1, 10**9),
                        default=defaults.max_states,
                        help="A* gives up past this many states in memory (default %(default)s)")
    parser.add_argument("--max-seconds", type=float_in(0, 86400, "s", lo_open=True),
                        default=defaults.max_seconds,
                        help="A* gives up after this planning time (default %(default)s s)")


def _run_solve(args: argparse.Namespace) -> int:
    from drake_push.planning.search.astar import AStarLimits  # loaded on use: keeps the CLI start-up fast
    from drake_push.planning.search.planners import solve  # loaded on use: keeps the CLI start-up fast
    from drake_push.planning.search.problem_file import (  # loaded on use: keeps the CLI start-up fast
        load_problem,  # loaded on use: keeps the CLI start-up fast
    )
    names = _algorithm_names(args.algorithm)
    problem = load_problem(args.problem)
    limits = AStarLimits(args.max_objects, args.max_states, args.max_seconds)
    result = {"algorithms": {name: solve(problem, name, args.seed, limits).to_json()
                             for name in names}}
    emit(result, args.json, _solve_table)
    return 0


def _solve_table(result: dict) -> str:
    lines = []
    if "candidates" in result:
        lines.append(f"target {result['target']}: candidate poses {result['candidates']}")
    rows = []
    for name, plan in result["algorithms"].items():
        rows.append({
            "algorithm": name,
            "expected_time": plan["expected_time"] if plan["order"] is not None else "-",
            "planning_time_s": plan["planning_time_s"],
            "order": " ".join(plan["order"]) if plan["order"] is not None else plan["failure"],
        })
    lines.append(format_table(rows))
    if "run" in result:
        run = result["run"]
        lines.append(f"run: found={run['found']} after {run['time']:.1f} s, replans {run['replans']},"
                     f" removed {' '.join(s['removed'] for s in run['steps'])}")
    if "demo" in result:
        demo = result["demo"]
        lines.append(f"diagram ({demo['algorithm']}): found={demo['found']} after {demo['removals']} removals"
                     f" ({demo['search_time']:.1f} s), replans {demo['replans']},"
                     f" target pixels at the start {demo['initial_visible_fraction']:.0%}"
                     f" of {demo['silhouette_px']}" + (f"; {demo['failure']}" if demo["failure"] else ""))
        lines.append(format_table([{
            "removed": s["removed"], "placed": s["placement"],
            "revealed": " ".join(s["revealed"]) or "-",
            "target_px": f"{s['visible_fraction']:.0%}",
            "ray_cast": "visible" if s["ray_cast_visible"] else "hidden",
            "t_s": round(s["elapsed"], 1),
        } for s in demo["steps"]]))
        lines.append(f"replay {demo['html']}  (camera images beside it)")
    return "\n".join(lines)


#: The C-space grid steps ``search scene --resolution`` takes (m): finer grids grow as 1/step^3.
RESOLUTION_RANGE = (0.005, 0.2)


def _add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    from drake_push.planning.search.planners import ALGORITHMS  # loaded on use: keeps the CLI start-up fast
    parser.add_argument("scenario", help="scenario YAML with a camera and task.search_target")
    parser.add_argument("--algorithm", default="all",
                        help=f"planner: {', '.join(ALGORITHMS)} or all (default %(default)s)")
    lo, hi = RESOLUTION_RANGE
    parser.add_argument("--resolution", type=float_in(lo, hi, "m"), default=0.02,
                        help=f"target C-space grid step in m, {lo:g} to {hi:g} (default %(default)s)")
    parser.add_argument("--problem-out", default=None, metavar="JSON",
                        help="also write the abstract problem here (input of 'search solve')")
    parser.add_argument("--run", action="store_true",
                        help="carry the CC plan out until the target (the search_target object,"
                             " hidden from the planner) is fully visible")
    parser.add_argument("--html", default=None, metavar="FILE",
                        help="also carry the plan out in the Drake diagram (WAM, RgbdSensor) and write"
                             " its Meshcat replay here, camera images beside it (the planner:"
                             " --algorithm if one is named, else cc; removed objects go to the"
                             " placement support, not into explored space)")
    add_seed(parser)
    add_json_flag(parser)


def _run_scene(args: argparse.Namespace) -> int:
    import dataclasses as dc  # loaded on use: keeps the CLI start-up fast

    from drake_push.planning.search.execution import run_search  # loaded on use: keeps the CLI start-up fast
    from drake_push.planning.search.geometry import (  # loaded on use: keeps the CLI start-up fast
        CandidateGrid,
        search_problem,
    )
    from drake_push.planning.search.planners import solve  # loaded on use: keeps the CLI start-up fast
    from drake_push.scenario.resolve import load_world  # loaded on use: keeps the CLI start-up fast

    names = _algorithm_names(args.algorithm)
    problem_out = output_path(args.problem_out, "--problem-out") if args.problem_out else None
    html = output_path(args.html, "--html") if args.html else None
    if html is not None:
        output_dir(camera_image_dir(html), "--html's camera images")
    world = load_world(args.scenario)
    scenario = world.scenario
    camera = world.camera
    if camera is None:
        raise InputError(f"{args.scenario}: no camera: object search needs one")
    target_name = scenario.task.search_target
    if target_name is None:
        raise InputError(f"{args.scenario}: task.search_target: name the hidden object")
    target = world.objects[target_name]
    others = dc.replace(world, objects={k: v for k, v in world.objects.items() if k != target_name})
    grid = CandidateGrid(resolution=args.resolution)
    scene = search_problem(others, camera, target.type, grid)
    problem = scene.problem
    if problem_out is not None:
        write_text_atomically(problem_out, json.dumps(problem.to_dict(), indent=2) + "\n")
    result = {
        "scenario": scenario.name,
        "target": target_name,
        "candidates": scene.counts,
        "ray_backend": scene.backend,
        "problem": problem.to_dict(),
        "algorithms": {n: solve(problem, n, args.seed).to_json() for n in names},
    }
    if args.run:
        run = run_search(others, camera, target.type, target.pose, target.z, grid=grid,
                         seed=args.seed)
        result["run"] = {"found": run.found, "time": run.time, "replans": run.replans,
                         "initially_hidden": list(run.initially_hidden), "failure": run.failure,
                         "steps": [dc.asdict(step) for step in run.steps]}
    if html is not None:
        from drake_push.demos.search import run_search_demo  # loaded on use: keeps the CLI start-up fast

        demo = run_search_demo(world, html, algorithm=names[0] if len(names) == 1 else "cc",
                               resolution=args.resolution, seed=args.seed, source=args.scenario)
        result["demo"] = dc.asdict(demo)
    emit(result, args.json, _solve_table)
    return 0


def _algorithm_names(name: str) -> list[str]:
    from drake_push.planning.search.planners import ALGORITHMS  # loaded on use: keeps the CLI start-up fast
    if name == "all":
        return list(ALGORITHMS)
    if name in ALGORITHMS:
        return [name]
    raise InputError(f"unknown algorithm {name!r} (choose from {', '.join(ALGORITHMS)}, all)")



COMMANDS = [
    Command(name="solve", group="search",
            help="plan the order in which to remove objects to find a hidden target",
            add_arguments=_add_solve_arguments, run=_run_solve),
    Command(name="scene", group="search",
            help="a scenario's search problem (camera, ray casting, straight reaches) and plans",
            add_arguments=_add_scene_arguments, run=_run_scene),
]
