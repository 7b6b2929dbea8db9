"""``drake-push bench push-grasp``: thesis Table 2.1, push-grasp vs the uncertainty TSR.

Scenes (10 per clutter category, fixed seeds, written as scenario YAML under
``--scenes-dir``, default ``out/push_grasp_scenes``): the library table in
front of the WAM (base at (0, 0, 0.6)); the target, alternately a juice bottle
and a soda can, uniform in x in [0.65, 0.85] m, y in [-0.2, 0.2] m; obstacles
drawn from juice bottle, soda can, pop-tart box, salt shaker, battery pack, with
uniform yaw, placed around the target at a uniform bearing, with

* ``none``: no obstacle;
* ``medium``: 2-3 obstacles, 0.10-0.20 m (outline to outline) from the target,
  at least 0.05 m from each other;
* ``high``: 4 obstacles, 0.0175-0.0475 m from the target, at least 0.02 m from each other;

and every object inside the table top with a 0.05 m margin. Uncertainty is on
the target only: level sigma1..sigma4 (n = 1, 30, 50, 50 samples, the nominal
pose first). Both planners search the same space (by default 16 directions, 4 apertures,
7 lateral offsets; ``--directions`` and ``--offsets`` change it for both) with arm IK and
collision checks.

Execution: each plan is run in the quasi-static model against 20 fresh target
poses drawn inside the modelled uncertainty (from the Gaussian truncated at 2
sigma, kept inside the convex hull of the planning samples' positions and
their range of orientations), each with its own mu_c (uniform in the object's
range) and pressure kind; success = grasped at the end and no obstacle hit.
"""

from __future__ import annotations

import dataclasses as dc
import math
import time
from pathlib import Path

import numpy as np
import shapely

from drake_push.bench.settings import CLUTTER, SCENES_PER_CATEGORY, SIGMAS
from drake_push.core.errors import InputError
from drake_push.core.objects import furniture_type, object_type
from drake_push.core.uncertainty import sigma_level
from drake_push.core.world import place
from drake_push.planning import push_grasp
from drake_push.planning.execution import execute_plans
from drake_push.planning.grasp_candidates import N_DIRECTIONS
from drake_push.planning.grasp_scene import make_scene
from drake_push.planning.push_grasp import GraspPlanner, plan_push_grasp
from drake_push.planning.static_grasp import plan_static_grasp
from drake_push.runner import run_cases
from drake_push.scenario.resolve import load_world
from drake_push.scenario.schema import dumps_scenario
from drake_push.validation.scenes import OBSTACLE_TYPES, TABLE_X, TARGET_TYPES

#: (number of obstacles, outline distance to the target (m), min distance between obstacles (m))
CLUTTER_RULES = {
    "none": ((0, 0), (0.0, 0.0), 0.0),
    "medium": ((2, 3), (0.10, 0.20), 0.05),
    "high": ((4, 4), (0.0175, 0.0475), 0.02),
}

TABLE_MARGIN = 0.05

EXEC_SAMPLES = 20

EXEC_TRUNCATE = 2.0

#: Thesis Table 2.1: (TSR plans, PG plans, TSR mean s, PG mean s) per (clutter, sigma).
THESIS = {
    ("none", 1): (10, 10, 0.01, 0.02), ("medium", 1): (10, 10, 0.01, 0.04), ("high", 1): (5, 8, 0.54, 1.98),
    ("none", 2): (9, 10, 0.52, 0.58), ("medium", 2): (9, 10, 1.02, 1.17), ("high", 2): (0, 5, 1.97, 12.93),
    ("none", 3): (0, 10, 0.86, 1.00), ("medium", 3): (0, 10, 1.61, 5.17), ("high", 3): (0, 3, 3.22, 28.16),
    ("none", 4): (0, 5, 0.86, 1.44), ("medium", 4): (0, 0, 1.63, 3.91), ("high", 4): (0, 0, 3.08, 7.46),
}


def scene_dict(clutter: str, index: int, seed: int = 0) -> dict:
    """The scenario (as a YAML-ready dict) of scene ``index`` of a clutter category."""
    if clutter not in CLUTTER_RULES:
        raise InputError(f"clutter must be one of {', '.join(CLUTTER)}, got {clutter!r}")
    rng = np.random.default_rng([seed, CLUTTER.index(clutter), index])
    (n_lo, n_hi), (d_lo, d_hi), spacing = CLUTTER_RULES[clutter]
    top = furniture_type("table").support("top").polygon()
    top = shapely.affinity.translate(top, TABLE_X, 0.0).buffer(-TABLE_MARGIN)
    target_type = TARGET_TYPES[index % len(TARGET_TYPES)]
    for _ in range(1000):
        pose = np.array([rng.uniform(0.65, 0.85), rng.uniform(-0.2, 0.2), rng.uniform(-np.pi, np.pi)])
        target_fp = place(object_type(target_type).section(), pose)
        n = int(rng.integers(n_lo, n_hi + 1))
        placed, objects = [], []
        for k in range(n):
            kind = str(rng.choice(OBSTACLE_TYPES))
            section = object_type(kind).section()
            for _ in range(400):
                bearing, dist = rng.uniform(-np.pi, np.pi), rng.uniform(d_lo, d_hi)
                # centre along the bearing so the outline gap to the target is ``dist``
                yaw = rng.uniform(-np.pi, np.pi)
                u = np.array([math.cos(bearing), math.sin(bearing)])
                lo_r, hi_r = 0.0, 0.5
                for _ in range(30):
                    mid = 0.5 * (lo_r + hi_r)
                    fp = place(section, np.array([*(pose[:2] + mid * u), yaw]))
                    if fp.distance(target_fp) < dist:
                        lo_r = mid
                    else:
                        hi_r = mid
                fp = place(section, np.array([*(pose[:2] + hi_r * u), yaw]))
                if top.contains(fp) and all(fp.distance(q) >= spacing for q in placed):
                    placed.append(fp)
                    p = pose[:2] + hi_r * u
                    objects.append({"name": f"obstacle{k}", "type": kind,
                                    "pose": {"x": float(p[0]), "y": float(p[1]),
                                             "theta_deg": float(np.degrees(yaw))}})
                    break
            else:
                break
        if len(objects) == n and top.contains(target_fp):
            break
    else:
        raise InputError(f"could not generate {clutter} scene {index}")
    target = {"name": "target", "type": target_type,
              "pose": {"x": float(pose[0]), "y": float(pose[1]), "theta_deg": float(np.degrees(pose[2]))}}
    return {
        "name": f"push_grasp_{clutter}_{index}",
        "description": f"Table 2.1 scene: {clutter} clutter, scene {index} (seed {seed})",
        "robot": {"base": {"xyz": [0.0, 0.0, 0.6], "rpy_deg": [0, 0, 0]}},
        "furniture": [{"name": "table", "type": "table", "pose": {"x": TABLE_X, "y": 0.0, "theta_deg": 0}}],
        "objects": [target, *objects],
        "task": {"grasp_target": "target"},
    }


def write_scene(clutter: str, index: int, directory: Path, seed: int = 0) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{clutter}_{index:02d}.yaml"
    path.write_text(dumps_scenario(scene_dict(clutter, index, seed)))
    return path


def inside_samples(level, pose: np.ndarray, planning: np.ndarray, n: int, rng: np.random.Generator
                   ) -> np.ndarray:
    """n fresh poses inside the modelled uncertainty: drawn from the level's Gaussian truncated
    at EXEC_TRUNCATE sigma, kept when inside the convex hull of the planning samples'
    positions and their range of orientations (what the planner was told)."""
    if level.sigma_xy == 0 and level.sigma_theta == 0:
        return np.repeat(np.asarray(pose, dtype=float)[None], n, axis=0)
    hull = shapely.MultiPoint(planning[:, :2]).convex_hull
    lo, hi = planning[:, 2].min(), planning[:, 2].max()
    dist = level.distribution(pose, truncate=EXEC_TRUNCATE, include_mean=False)
    out = np.zeros((0, 3))
    for _ in range(200):
        cand = dist.sample(4 * n, rng)
        keep = shapely.contains_xy(hull, cand[:, 0], cand[:, 1]) & (cand[:, 2] >= lo) & (cand[:, 2] <= hi)
        out = np.vstack([out, cand[keep]])
        if len(out) >= n:
            return out[:n]
    raise InputError("could not draw execution samples inside the planning samples' hull")


@dc.dataclass(frozen=True)
class Case:
    clutter: str
    index: int
    seed: int
    path: str
    sigmas: tuple[int, ...] = SIGMAS
    exec_samples: int = EXEC_SAMPLES
    #: the planners' search space (None: the planner's defaults)
    n_directions: int | None = None
    offsets: tuple[float, ...] | None = None


def run_scene(case: Case) -> list[dict]:
    """Both planners at every uncertainty level on one scene, and the executions."""
    world = load_world(case.path)
    planner = GraspPlanner(world, "target", n_directions=case.n_directions, offsets=case.offsets)
    pose = world.object("target").pose
    rows = []
    for sigma in case.sigmas:
        level = sigma_level(sigma)
        rng = np.random.default_rng([case.seed, CLUTTER.index(case.clutter), case.index, sigma])
        goal = level.distribution(pose).sample(level.samples, rng)
        scene = make_scene(world, "target", goal_samples=goal, seed=case.seed)
        plans = [plan_static_grasp(planner, scene), plan_push_grasp(planner, scene)]
        fresh = [inside_samples(level, pose, goal, case.exec_samples, rng)] * len(plans)
        executions = execute_plans(planner, scene, plans, fresh, rng)
        for plan, ex in zip(plans, executions, strict=True):
            rows.append({"clutter": case.clutter, "scene": case.index, "sigma": sigma,
                         "planner": plan.planner,
                         "planned": plan.success, "plan_s": plan.planning_s,
                         "plan_cpu_s": plan.planning_cpu_s, "setup_s": planner.setup_s,
                         "reason": plan.reason, "push_distance": plan.push_distance,
                         "executed_success_rate": ex.success_rate if plan.success else None,
                         "exec_failures": sorted({r for r in ex.reasons if r})})
    return rows


def summarise(rows: list[dict], scenes: int) -> list[dict]:
    cells = []
    for clutter in CLUTTER:
        for sigma in SIGMAS:
            for planner in ("tsr", "pg"):
                sel = [r for r in rows if r["clutter"] == clutter and r["sigma"] == sigma
                       and r["planner"] == planner]
                if not sel:
                    continue
                ok = [r for r in sel if r["planned"]]
                rates = [r["executed_success_rate"] for r in ok]
                thesis = THESIS[(clutter, sigma)]
                cells.append({
                    "clutter": clutter, "sigma": sigma, "planner": planner, "scenes": len(sel),
                    "planned": len(ok), "mean_plan_s": float(np.mean([r["plan_s"] for r in sel])),
                    "max_plan_s": float(np.max([r["plan_s"] for r in sel])),
                    "mean_plan_cpu_s": float(np.mean([r["plan_cpu_s"] for r in sel])),
                    "executed_success_rate": float(np.mean(rates)) if rates else None,
                    "thesis_planned": thesis[0 if planner == "tsr" else 1],
                    "thesis_mean_s": thesis[2 if planner == "tsr" else 3],
                })
    return cells


def checks(cells: list[dict]) -> dict:
    """The issue's goals, evaluated on the summary."""
    by = {(c["clutter"], c["sigma"], c["planner"]): c for c in cells}
    keys = {(c["clutter"], c["sigma"]) for c in cells}
    full = all(c["scenes"] == SCENES_PER_CATEGORY for c in cells)
    tsr_within_2 = all(abs(by[(*k, "tsr")]["planned"] - THESIS[k][0]) <= 2 for k in keys)
    pg_ge_thesis = all(by[(*k, "pg")]["planned"] >= THESIS[k][1] for k in keys)
    pg_ge_tsr = all(by[(*k, "pg")]["planned"] >= by[(*k, "tsr")]["planned"] for k in keys)
    pg_fast = all(by[(*k, "pg")]["mean_plan_s"] <= 0.5 for k in keys)
    rates = [c["executed_success_rate"] for c in cells if c["planner"] == "pg" and c["executed_success_rate"]
             is not None]
    return {"full_scene_counts": full, "tsr_within_2_of_thesis": tsr_within_2,
            "pg_at_least_thesis_pg": pg_ge_thesis, "pg_at_least_our_tsr": pg_ge_tsr,
            "pg_mean_plan_s_le_0.5": pg_fast,
            "pg_executed_success_ge_0.95": bool(rates) and min(rates) >= 0.95}


def search_offsets(max_offset: float, step: float) -> tuple[float, ...]:
    """Lateral offsets 0, +-step, ... up to +-max_offset (m), smallest first."""
    if not (step >= 0.001 and 0 <= max_offset <= 0.2):
        raise InputError(f"--offsets: need 0 <= MAX <= 0.2 m and STEP >= 0.001 m, got {max_offset} {step}")
    k = np.arange(1, math.floor(max_offset / step + 1e-9) + 1)
    return (0.0, *[float(v) for o in np.round(k * step, 4) for v in (o, -o)])


def run_bench(scenes: int = SCENES_PER_CATEGORY, seed: int = 0,
              scenes_dir: str | Path = "out/push_grasp_scenes", workers: int = 1, dask: str | None = None,
              clutter: tuple[str, ...] = CLUTTER, n_directions: int | None = None,
              offsets: tuple[float, ...] | None = None) -> dict:
    start = time.perf_counter()
    directory = Path(scenes_dir)
    cases = [Case(c, i, seed, str(write_scene(c, i, directory, seed)), n_directions=n_directions,
                  offsets=offsets) for c in clutter for i in range(scenes)]
    results = run_cases(run_scene, cases, workers=workers, dask_address=dask, desc="push-grasp scenes")
    rows = [r for scene_rows in results for r in scene_rows]
    cells = summarise(rows, scenes)

    search = {"directions": n_directions or N_DIRECTIONS,
              "offsets": list(offsets or push_grasp.OFFSETS),
              "proximals": list(push_grasp.PRESHAPE_PROXIMALS)}
    return {"cells": cells, "checks": checks(cells), "scenes_dir": str(directory), "seed": seed,
            "search": search, "wall_s": time.perf_counter() - start, "rows": rows}


def table_2_1(cells: list[dict]) -> str:
    """The summary laid out as thesis Table 2.1: one row per clutter category and planner, one column
    per uncertainty level; each entry "planned/scenes (thesis) mean s (thesis)"."""
    by = {(c["clutter"], c["sigma"], c["planner"]): c for c in cells}
    sigmas = [s for s in SIGMAS if any(c["sigma"] == s for c in cells)]
    head = ["clutter", "planner", *(f"sigma{s}: plans (thesis), mean s (thesis)" for s in sigmas)]
    body = []
    for clutter in CLUTTER:
        for planner, name in (("tsr", "TSR"), ("pg", "push-grasp")):
            entries = []
            for s in sigmas:
                c = by.get((clutter, s, planner))
                entries.append("" if c is None else f"{c['planned']}/{c['scenes']} ({c['thesis_planned']}/"
                               f"{SCENES_PER_CATEGORY}), {c['mean_plan_s']:.2f} ({c['thesis_mean_s']:.2f})")
            if any(entries):
                body.append([clutter, name, *entries])
    widths = [max(len(r[i]) for r in [head, *body]) for i in range(len(head))]
    lines = ["  ".join(x.ljust(w) for x, w in zip(row, widths, strict=True)).rstrip()
             for row in [head, *body]]
    return "\n".join(["Table 2.1 (ours beside the thesis, in parentheses):", *lines])
