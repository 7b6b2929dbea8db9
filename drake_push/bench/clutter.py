"""``drake-push bench clutter``: thesis ch. 3 (Table 3.1, Fig. 3.6 / 3.7), three planners in clutter.

Scenes: the library table in front of the WAM (base at (0, 0, 0.6)); six objects, a target
(alternately juice bottle and soda can) and five obstacles (juice bottle, soda can, pop-tart box,
salt shaker, battery pack, drawn uniformly), each with its centre uniform in the 0.4 x 0.5 m
rectangle x in [0.70, 1.10], y in [-0.25, 0.25] and a uniform yaw; a draw that interpenetrates an
object placed before it is redrawn. Seeds are fixed; scenes are written as scenario YAML.

Per scene and planner (clutter, push, static; same search space: 13 approach directions within
60 deg of the robot-to-target bearing, 13 lateral offsets in [-6, 6] cm), every candidate is
evaluated (planar steps 1-5 of thesis 3.1.2, each timed in wall-clock and in CPU time, since the
machines are shared): ``grasps`` = candidates accepted. Then
the accepted ones, in order of preference, go through arm IK and collision checks until one passes
(at most ``MAX_ARM_TRIES``): the scene *has a grasp* when one does, and the time to the first
feasible grasp is the evaluation time up to that candidate plus the arm checks spent. Complexity
= 1 / (static grasps found); the 60 most complex scenes are those with the fewest static grasps.
"""

from __future__ import annotations

import dataclasses as dc
import time
from pathlib import Path

import numpy as np

from drake_push.bench.settings import N_SCENES
from drake_push.capture.region import PUSH_HEIGHT
from drake_push.capture.trajectory_db import TrajectorySpec, trajectory_db
from drake_push.core.errors import InputError
from drake_push.planning.clutter_grasp import PLANNERS, PRESHAPE, ClutterScene
from drake_push.runner import run_cases
from drake_push.scenario.resolve import load_world
from drake_push.validation.scenes import OBSTACLE_TYPES, TARGET_TYPES, write_scene
from drake_push.viz.figures import save_figure

TOP_COMPLEX = 60

#: Thesis Table 3.1: (s per grasp evaluation, s to the first feasible grasp).
THESIS = {"clutter": (0.14, 0.62), "push": (0.08, 2.43), "static": (0.03, 2.44)}


@dc.dataclass(frozen=True)
class Case:
    index: int
    path: str
    seed: int = 0
    with_arm: bool = True
    max_arm_tries: int = 8


def run_scene(case: Case) -> dict:
    """Every candidate under the three planners on one scene, the arm checks, and the timings."""
    world = load_world(case.path)
    t = time.perf_counter()
    scene = ClutterScene(world, "target", seed=case.seed)
    if case.with_arm:
        scene.arm  # noqa: B018 - builds the arm's planning model: setup, not planning time
    cands = scene.candidates()
    out: dict = {"scene": case.index, "path": case.path, "setup_s": time.perf_counter() - t, "planners": {}}
    for planner in PLANNERS:
        times, cpu, oks, stages = [], [], [], {}
        evs = []
        for direction, offset in cands:
            t, c = time.perf_counter(), time.process_time()
            ev = scene.evaluate(planner, direction, offset)
            times.append(time.perf_counter() - t)
            cpu.append(time.process_time() - c)
            evs.append(ev)
            oks.append(ev.success)
            if not ev.success:
                stages[ev.stage] = stages.get(ev.stage, 0) + 1
        cum = np.cumsum(times)
        accepted = [i for i, ok in enumerate(oks) if ok]
        first_planar = float(cum[accepted[0]]) if accepted else None
        first, arm_s, tries, arm_fail = None, 0.0, 0, {}
        if accepted and case.with_arm:
            for i in accepted[:case.max_arm_tries]:
                tries += 1
                t = time.perf_counter()
                arm = scene.arm_check(evs[i])
                arm_s += time.perf_counter() - t
                if arm.success:
                    first = float(cum[i]) + arm_s
                    break
                arm_fail[arm.stage] = arm_fail.get(arm.stage, 0) + 1
        elif accepted:
            first = first_planar
        out["planners"][planner] = {
            "grasps": len(accepted), "evaluations": len(cands), "eval_s_mean": float(np.mean(times)),
            "eval_cpu_s_mean": float(np.mean(cpu)),
            "eval_s_max": float(np.max(times)), "first_planar_s": first_planar, "first_grasp_s": first,
            "has_grasp": first is not None, "arm_tries": tries, "arm_failures": arm_fail,
            "rejections": stages,
        }
    return out


def summarise(rows: list[dict], top: int = TOP_COMPLEX) -> dict:
    """The issue's JSON from per-scene rows."""
    order = sorted(rows, key=lambda r: (r["planners"]["static"]["grasps"], r["scene"]))
    top_ids = {r["scene"] for r in order[:top]}
    planners = {}
    for p in PLANNERS:
        stats = [r["planners"][p] for r in rows]
        evals = sum(s["evaluations"] for s in stats)
        firsts = [s["first_grasp_s"] for s in stats if s["first_grasp_s"] is not None]
        planners[p] = {
            "eval_ms_mean": 1e3 * sum(s["eval_s_mean"] * s["evaluations"] for s in stats) / max(evals, 1),
            "first_grasp_ms_median": 1e3 * float(np.median(firsts)) if firsts else None,
            "scenes_with_grasp": sum(s["has_grasp"] for s in stats),
            "scenes_with_grasp_top60": sum(r["planners"][p]["has_grasp"] for r in rows
                                           if r["scene"] in top_ids),
            "grasps_per_scene_mean": float(np.mean([s["grasps"] for s in stats])),
        }
    return {"scenes": len(rows), "planners": planners}


def extras(rows: list[dict]) -> dict:
    """Diagnostics beyond the issue's JSON (printed in the table, or with ``--rows``)."""
    out = {}
    for p in PLANNERS:
        stats = [r["planners"][p] for r in rows]
        planar = [s["first_planar_s"] for s in stats if s["first_planar_s"] is not None]
        rej: dict[str, int] = {}
        arm: dict[str, int] = {}
        for s in stats:
            for k, v in s["rejections"].items():
                rej[k] = rej.get(k, 0) + v
            for k, v in s["arm_failures"].items():
                arm[k] = arm.get(k, 0) + v
        out[p] = {"eval_ms_max": 1e3 * max(s["eval_s_max"] for s in stats),
                  "eval_cpu_ms_mean": 1e3 * float(np.mean([s["eval_cpu_s_mean"] for s in stats])),
                  "first_planar_ms_median": 1e3 * float(np.median(planar)) if planar else None,
                  "scenes_with_planar_grasp": sum(s["grasps"] > 0 for s in stats),
                  "rejections": rej, "arm_failures": arm}
    covered = all(r["planners"]["clutter"]["has_grasp"] or not (r["planners"]["push"]["has_grasp"]
                  or r["planners"]["static"]["has_grasp"]) for r in rows)
    out["clutter_covers_push_and_static"] = covered
    out["setup_s_mean"] = float(np.mean([r["setup_s"] for r in rows]))
    return out


def figure(rows: list[dict], path: str | Path) -> Path:
    """Like thesis Fig. 3.6 / 3.7: grasps found and time to the first grasp per scene, scenes
    ordered by complexity (fewest static grasps to the right)."""
    import matplotlib  # matplotlib loads only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # matplotlib loads only when a figure is drawn


    order = sorted(rows, key=lambda r: (-r["planners"]["static"]["grasps"], -r["scene"]))
    x = np.arange(len(order))
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2))
    colours = {"clutter": "tab:red", "push": "tab:blue", "static": "tab:green"}
    for p in PLANNERS:
        a.plot(x, [r["planners"][p]["grasps"] for r in order], ".-", color=colours[p], label=p, lw=0.8)
        t = [r["planners"][p]["first_grasp_s"] for r in order]
        b.semilogy([i for i, v in zip(x, t, strict=True) if v is not None],
                   [1e3 * v for v in t if v is not None], "o", ms=3, color=colours[p], label=p)
    a.set_xlabel("scenes, increasing complexity (1 / static grasps)")
    a.set_ylabel("grasps found")
    a.set_title("grasps found per scene (cf. thesis Fig. 3.6)")
    a.legend()
    b.set_xlabel("scenes, increasing complexity")
    b.set_ylabel("time to first feasible grasp (ms)")
    b.set_title("planning time (cf. thesis Fig. 3.7); missing: no grasp")
    b.legend()
    fig.tight_layout()
    path = save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def run_bench(scenes: int = N_SCENES, seed: int = 0, scenes_dir: str | Path = "out/clutter_scenes",
              workers: int = 1, dask: str | None = None, with_arm: bool = True,
              figure_path: str | Path | None = "out/clutter_bench.png") -> tuple[dict, list[dict]]:
    """The benchmark: (the issue's JSON summary, per-scene rows)."""
    if scenes < 1:
        raise InputError(f"--scenes must be >= 1, got {scenes}")
    _warm_databases()
    directory = Path(scenes_dir)
    cases = [Case(i, str(write_scene(i, directory, seed)), seed, with_arm) for i in range(scenes)]
    rows = run_cases(run_scene, cases, workers=workers, dask_address=dask, desc="clutter scenes")
    summary = summarise(rows, min(TOP_COMPLEX, scenes))
    if figure_path is not None:
        figure(rows, figure_path)
    return summary, rows


def _warm_databases() -> None:
    """Build (or load) every object's trajectory database once, before the workers start."""
    for name in sorted(set(TARGET_TYPES) | set(OBSTACLE_TYPES)):
        trajectory_db(TrajectorySpec(name, PRESHAPE.spread, PRESHAPE.proximal, PUSH_HEIGHT))


def database_report(names: tuple[str, ...] | None = None) -> list[dict]:
    """Build time (as recorded when built) and on-disk size of each object's database."""
    out = []
    for name in names or sorted(set(TARGET_TYPES) | set(OBSTACLE_TYPES)):
        t = time.perf_counter()
        db = trajectory_db(TrajectorySpec(name, PRESHAPE.spread, PRESHAPE.proximal, PUSH_HEIGHT))
        out.append({"object": name, "build_s": db.build_s, "load_s": time.perf_counter() - t,
                    "file_bytes": db.file_bytes, "trajectories": int(db.poses.shape[0] * db.poses.shape[1]),
                    "grid": [len(db.y), len(db.theta)], "samples_per_trajectory": int(db.poses.shape[2]),
                    "cache": db.cache_state})
    return out
