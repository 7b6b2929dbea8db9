"""``drake-push bench search``: the object-search benchmark of thesis 5.8 (Fig. 5.7-5.9).

Random table scenes with n in {4, 6, 8, 10, 12} objects, half juice bottles and
half large boxes, uniform (position and yaw, no interpenetration) over the
1.4 x 0.8 m table top; a salt shaker is the hidden target and the camera sits
on the robot's side of the table, looking down at it. Each scene becomes an
abstract problem by ray casting and straight reaches
(:mod:`drake_push.planning.search.geometry`) and is solved by the four
planners. Scenes whose accessibility came out cyclic (a reach lane crossing
unexplored space hidden by an object that waits for it) are redrawn and counted.

Per n and planner: mean expected time with a 95% confidence interval, mean
(and median) planning time; the fraction of scenes where greedy is optimal
(thesis: 50% of 2000), the worst greedy / optimal ratio (thesis: 2.04), the
fraction where CC is optimal (thesis: all 2000), and the largest connected
component (mean and histogram, Fig. 5.9). Optimal means A*'s expected time.
A 40-object scene over the six shelves of two bookshelves checks that CC
scales (goal: under 1 s).
"""

from __future__ import annotations

import dataclasses as dc
import itertools
import math
import time
from pathlib import Path

import numpy as np
import shapely

from drake_push.bench.settings import COMPONENT_SIZES
from drake_push.core.errors import InputError
from drake_push.core.objects import furniture_type, object_type
from drake_push.core.world import place
from drake_push.planning.search.components import components_plan
from drake_push.planning.search.geometry import CandidateGrid, look_at_camera, search_problem
from drake_push.planning.search.planners import solve
from drake_push.planning.search.problem import SearchProblem, expected_time
from drake_push.scenario.resolve import build_world
from drake_push.scenario.schema import FurnitureConfig, ObjectConfig, PlanarPose, Scenario
from drake_push.viz.figures import save_figure

TABLE_Z = 0.73  # top of the library's table

#: Camera on the robot's side of the table (the robot reaches along +x), looking down.
CAMERA_P = (-1.3, 0.0, TABLE_Z + 0.8)

CAMERA_LOOK = (0.0, 0.0, TABLE_Z)

TARGET_TYPE = "salt_shaker"

ALGOS = ("random", "greedy", "astar", "cc")

REL_TOL = 1e-9


@dc.dataclass(frozen=True)
class Case:
    n: int
    index: int
    seed: int
    resolution: float


def random_table_scenario(n: int, rng: np.random.Generator, tries: int = 500,
                          restarts: int = 200):
    """A scenario with n objects (half juice bottles, half large boxes) placed
    uniformly on the table top without overlap (rejection sampling; a scene
    that jams is started again from scratch, so the placement stays uniform)."""
    region = furniture_type("table").support("top").polygon()
    x0, y0, x1, y1 = region.bounds
    kinds = ["juice_bottle"] * (n - n // 2) + ["large_box"] * (n // 2)
    kinds = [kinds[i] for i in rng.permutation(n)]
    sections = {k: object_type(k).section() for k in set(kinds)}
    # bounding and inscribed circles about the origin: most tests without shapely
    radius = {k: float(np.max(np.linalg.norm(np.asarray(g.exterior.coords), axis=1)))
              for k, g in sections.items()}
    inner = {k: float(g.exterior.distance(shapely.Point(0.0, 0.0))) for k, g in sections.items()}
    outline = {k: np.asarray(g.exterior.coords)[:-1] for k, g in sections.items()}
    batch = 64
    for _ in range(restarts):
        placed, configs = [], []
        centres = np.zeros((0, 2))
        radii, inners = np.zeros(0), np.zeros(0)
        for i, kind in enumerate(kinds):
            pose = None
            for _ in range(tries // batch + 1):
                poses = np.column_stack([rng.uniform(x0, x1, batch), rng.uniform(y0, y1, batch),
                                         rng.uniform(0, 2 * np.pi, batch)])
                c, s_ = np.cos(poses[:, 2]), np.sin(poses[:, 2])
                vx = c[:, None] * outline[kind][:, 0] - s_[:, None] * outline[kind][:, 1] + poses[:, :1]
                vy = s_[:, None] * outline[kind][:, 0] + c[:, None] * outline[kind][:, 1] + poses[:, 1:2]
                ok = (vx.min(1) >= x0) & (vx.max(1) <= x1) & (vy.min(1) >= y0) & (vy.max(1) <= y1)
                dist = np.linalg.norm(poses[:, None, :2] - centres[None], axis=2)  # (batch, placed)
                ok &= ~np.any(dist < inners + inner[kind], axis=1)  # inscribed circles overlap
                near = dist < radii + radius[kind]  # bounding circles overlap: ask shapely
                for k in np.flatnonzero(ok):
                    fp = place(sections[kind], poses[k])
                    if not any(placed[j].intersects(fp) for j in np.flatnonzero(near[k])):
                        pose = poses[k]
                        break
                if pose is not None:
                    break
            if pose is None:
                break  # jammed: start the scene again
            placed.append(fp)
            centres = np.vstack([centres, pose[:2]])
            radii = np.append(radii, radius[kind])
            inners = np.append(inners, inner[kind])
            configs.append(ObjectConfig(f"{kind.split('_')[-1]}{i}", kind,
                                        PlanarPose(float(pose[0]), float(pose[1]),
                                                   float(np.degrees(pose[2])))))
        if len(configs) == n:
            return Scenario(name=f"search_table_{n}", objects=configs,
                            furniture=[FurnitureConfig("table", "table", PlanarPose())])
    raise InputError(f"could not place {n} objects on the table")


def run_scene(case: Case) -> dict:
    """Build one random scene (redrawing cyclic ones) and run every planner on it."""
    rng = np.random.default_rng([case.seed, case.n, case.index])
    camera = look_at_camera(CAMERA_P, CAMERA_LOOK)
    redrawn = 0
    while True:
        world = build_world(random_table_scenario(case.n, rng), "bench scene")
        t0 = time.perf_counter()
        try:
            scene = search_problem(world, camera, object_type(TARGET_TYPE),
                                   CandidateGrid(resolution=case.resolution))
            break
        except InputError:
            redrawn += 1
            if redrawn > 50:
                raise
    geometry_s = time.perf_counter() - t0
    problem = scene.problem
    plans = {a: solve(problem, a, seed=case.index) for a in ALGOS}
    for a, plan in plans.items():
        if not plan.success:
            raise RuntimeError(f"{a} failed on scene n={case.n} #{case.index}: {plan.reason}")
    return {
        "n": case.n,
        "expected_time": {a: p.expected_time for a, p in plans.items()},
        "plan_s": {a: p.planning_s for a, p in plans.items()},
        "largest_component": max(len(c) for c in problem.components()),
        "volumes": len(problem.volumes),
        "geometry_s": geometry_s,
        "redrawn": redrawn,
    }


def summarise(results: list[dict]) -> list[dict]:
    """The per-n rows of the benchmark JSON."""
    rows = []
    for n in sorted({r["n"] for r in results}):
        rs = [r for r in results if r["n"] == n]
        E = {a: np.array([r["expected_time"][a] for r in rs]) for a in ALGOS}
        T = {a: np.array([r["plan_s"][a] for r in rs]) for a in ALGOS}
        opt = E["astar"]
        largest = np.array([r["largest_component"] for r in rs])
        algorithms = {}
        for a in ALGOS:
            ci = 1.96 * E[a].std(ddof=1) / math.sqrt(len(rs)) if len(rs) > 1 else float("nan")
            algorithms[a] = {"expected_time_mean": float(E[a].mean()), "expected_time_ci95": float(ci),
                             "plan_s_mean": float(T[a].mean()), "plan_s_median": float(np.median(T[a]))}
        rows.append({
            "n": n,
            "scenes": len(rs),
            "algorithms": algorithms,
            "greedy_optimal_fraction": float(np.mean(E["greedy"] <= opt * (1 + REL_TOL))),
            "greedy_worst_ratio": float(np.max(E["greedy"] / opt)),
            "cc_optimal_fraction": float(np.mean(E["cc"] <= opt * (1 + REL_TOL))),
            "largest_component_mean": float(largest.mean()),
            "largest_component_histogram": {int(k): int(v) for k, v in
                                            zip(*np.unique(largest, return_counts=True), strict=True)},
            "geometry_s_mean": float(np.mean([r["geometry_s"] for r in rs])),
            "redrawn_scenes": int(sum(r["redrawn"] for r in rs)),
        })
    return rows


def shelf_scene(n_objects: int = 40, seed: int = 0, resolution: float = 0.02) -> dict:
    """A scene of ``n_objects`` over the six shelves of two bookshelves; CC's time on it."""
    rng = np.random.default_rng(seed)
    shelf = furniture_type("bookshelf")
    furniture = [FurnitureConfig("left", "bookshelf", PlanarPose(0.0, 0.46, 0.0)),
                 FurnitureConfig("right", "bookshelf", PlanarPose(0.0, -0.46, 0.0))]
    supports = [(f, s) for f in furniture for s in shelf.supports if s.name.startswith("shelf")]
    kinds = ("juice_bottle", "poptart_box", "soda_can")
    objects, placed = [], {}
    for i in range(n_objects):
        f, s = supports[i % len(supports)]
        kind = kinds[rng.integers(len(kinds))]
        section = object_type(kind).section()
        x0, x1, y0, y1 = s.region
        for _ in range(5000):
            pose = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1) + f.pose.y,
                             rng.uniform(0, 2 * np.pi)])
            fp = place(section, pose)
            inside = fp.bounds[0] >= x0 and fp.bounds[2] <= x1 and \
                fp.bounds[1] >= y0 + f.pose.y + 0.01 and fp.bounds[3] <= y1 + f.pose.y - 0.01
            key = (f.name, s.name)
            if inside and not any(fp.distance(p) < 0.005 for p in placed.get(key, [])):
                placed.setdefault(key, []).append(fp)
                break
        else:
            raise InputError("could not place the shelf objects")
        objects.append(ObjectConfig(f"o{i}", kind, PlanarPose(float(pose[0]), float(pose[1]),
                                                              float(np.degrees(pose[2]))),
                                    f"{f.name}/{s.name}"))
    world = build_world(Scenario(name="search_shelves_40", furniture=furniture, objects=objects),
                        "shelf scene")
    camera = look_at_camera((-1.6, 0.0, 1.7), (0.0, 0.0, 0.8), fov_y_deg=75.0)
    t0 = time.perf_counter()
    scene = search_problem(world, camera, object_type(TARGET_TYPE), CandidateGrid(resolution))
    geometry_s = time.perf_counter() - t0
    cc = solve(scene.problem, "cc")
    greedy = solve(scene.problem, "greedy")
    astar = solve(scene.problem, "astar")
    return {
        "objects": scene.problem.n,
        "volumes": len(scene.problem.volumes),
        "component_sizes": sorted(cc.stats.get("component_sizes", []), reverse=True),
        "cc_plan_s": cc.planning_s,
        "cc_expected_time": cc.expected_time,
        "greedy_expected_time": greedy.expected_time,
        "astar_failure": astar.reason if not astar.success else None,
        "geometry_s": geometry_s,
    }


def plot(out: dict, path: str | Path) -> None:
    """Expected time and planning time against n per planner (Fig. 5.7-like), and
    the histogram of the largest component (Fig. 5.9-like), as one PNG."""
    import matplotlib  # matplotlib loads only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # matplotlib loads only when a figure is drawn

    rows = out["per_n"]
    ns = [r["n"] for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    style = {"random": ("o", "-"), "greedy": ("s", "-"), "astar": ("^", "--"), "cc": ("x", ":")}
    for a in ALGOS:
        mean = [r["algorithms"][a]["expected_time_mean"] for r in rows]
        ci = [r["algorithms"][a]["expected_time_ci95"] for r in rows]
        marker, line = style[a]
        axes[0].errorbar(ns, mean, yerr=ci, marker=marker, linestyle=line, capsize=3, label=a)
        axes[1].semilogy(ns, [r["algorithms"][a]["plan_s_mean"] for r in rows], marker=marker,
                         linestyle=line, label=a)
    axes[0].set(xlabel="number of objects", ylabel="expected time to find the target (s)",
                title="expected time (mean, 95% CI)")
    axes[1].set(xlabel="number of objects", ylabel="planning time (s)", title="planning time (mean)")
    for ax in axes[:2]:
        ax.legend()
        ax.grid(alpha=0.3)
    sizes = sorted({int(k) for r in rows for k in r["largest_component_histogram"]})
    width = 0.8 / len(rows)
    for k, r in enumerate(rows):
        hist = {int(s): c for s, c in r["largest_component_histogram"].items()}
        axes[2].bar(np.array(sizes) + (k - len(rows) / 2 + 0.5) * width,
                    [hist.get(s, 0) for s in sizes], width, label=f"n = {r['n']}")
    axes[2].set(xlabel="largest connected component (objects)", ylabel="scenes",
                title="largest component size")
    axes[2].legend()
    fig.tight_layout()
    path = save_figure(fig, path, dpi=120)
    plt.close(fig)


#: Every this-many-th object of :func:`independent_problem` hides a volume of its own: the problem's
#: occluder table (distinct occluder sets x objects) stays within its bound at 10,000 objects.
HIDING_EVERY = 4


def independent_problem(n: int, seed: int = 0) -> SearchProblem:
    """``n`` objects, none blocking another, every :data:`HIDING_EVERY`-th hiding one volume of its
    own, the others nothing (times 1-10 s, volumes 0.1-5): ``n`` independent components, the case
    whose merge grew as n^2."""
    rng = np.random.default_rng(seed)
    t, v = rng.uniform(1, 10, n), rng.uniform(0.1, 5, n)
    return SearchProblem.build({f"o{i}": (float(t[i]), []) for i in range(n)},
                               [([f"o{i}"], float(v[i])) for i in range(0, n, HIDING_EVERY)])


def components_growth(sizes: tuple[int, ...] = COMPONENT_SIZES, seed: int = 0) -> dict:
    """CC's planning time on :func:`independent_problem` of each size, and its growth: the slope of
    log(time) against log(n) between consecutive sizes (1: linear, 2: quadratic) and overall."""
    rows = []
    for n in sizes:
        problem = independent_problem(n, seed)
        start = time.perf_counter()
        result = components_plan(problem)
        seconds = time.perf_counter() - start
        rows.append({"n": n, "plan_s": seconds, "ms_per_1000": 1e6 * seconds / n,
                     "components": len(result.component_sizes),
                     "expected_time": expected_time(problem, result.order)})
    for a, b in itertools.pairwise(rows):
        b["exponent_from_previous"] = math.log(b["plan_s"] / a["plan_s"]) / math.log(b["n"] / a["n"])
    first, last = rows[0], rows[-1]
    overall = (math.log(last["plan_s"] / first["plan_s"]) / math.log(last["n"] / first["n"])
               if len(rows) > 1 else None)
    return {"seed": seed, "sizes": rows, "exponent": overall}
