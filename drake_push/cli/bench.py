"""``drake-push bench ...``: the thesis' reproductions (JSON with ``--json``)."""

from __future__ import annotations

import argparse
import dataclasses as dc

from drake_push.bench.settings import (
    CLUTTER,
    COMPONENT_SIZES,
    N_SCENES,
    QUICK_SCENES,
    SCENES,
    SCENES_PER_CATEGORY,
    SIZES,
)
from drake_push.cli.common import Command, add_json_flag, add_runner_options, add_seed, emit, float_in, int_in
from drake_push.core.errors import InputError
from drake_push.core.paths import output_dir, output_path
from drake_push.viz.tables import format_fields, format_goals, format_table, format_value


def _clutter_bench_args(p: argparse.ArgumentParser) -> None:

    add_json_flag(p)
    add_seed(p)
    add_runner_options(p)
    p.add_argument("--scenes", type=int_in(1, 100_000), default=N_SCENES,
                   help="number of scenes (default %(default)s)")
    p.add_argument("--scenes-dir", default="out/clutter_scenes", help="where the scene YAML files go")
    p.add_argument("--figure", default="out/clutter_bench.png", help="PNG like thesis Fig. 3.6 / 3.7")
    p.add_argument("--no-arm", action="store_true", help="planar checks only (no IK / arm collision)")
    p.add_argument("--rows", action="store_true", help="add per-scene rows and diagnostics to the JSON")


def _clutter_bench_table(out: dict) -> str:
    from drake_push.bench.clutter import THESIS  # loaded on use: keeps the CLI start-up fast

    rows = []
    for p, s in out["planners"].items():
        rows.append({"planner": p, **s, "thesis_eval_ms": 1e3 * THESIS[p][0],
                     "thesis_first_ms": 1e3 * THESIS[p][1]})
    lines = [f"{out['scenes']} scenes", format_table(rows),
             "scenes_with_grasp: scenes where the planner found a grasp; scenes_with_grasp_top60: the "
             "same among the 60 scenes with the fewest static grasps (the most cluttered); "
             "eval_ms_mean: mean time per evaluated grasp; first_grasp_ms_median: median time to the "
             "first grasp; thesis_eval_ms, thesis_first_ms: the thesis' numbers"]
    if "extras" in out:
        lines += ["", format_fields(out["extras"])]
    return "\n".join(lines)


def _clutter_bench_run(args: argparse.Namespace) -> int:
    from drake_push.bench.clutter import extras, run_bench  # loaded on use: keeps the CLI start-up fast

    figure = output_path(args.figure, "--figure", figure=True)
    scenes_dir = output_dir(args.scenes_dir, "--scenes-dir")
    summary, rows = run_bench(args.scenes, args.seed, scenes_dir, args.workers, args.dask,
                              not args.no_arm, figure)
    out = dict(summary)
    if args.rows or not args.json:
        out["extras"] = extras(rows)
    if args.rows:
        out["rows"] = rows
    emit(out, args.json, _clutter_bench_table)
    return 0


def _trajectory_db_args(p: argparse.ArgumentParser) -> None:
    add_json_flag(p)


def _trajectory_db_run(args: argparse.Namespace) -> int:
    from drake_push.bench.clutter import database_report  # loaded on use: keeps the CLI start-up fast

    rows = database_report()
    emit({"objects": rows}, args.json, lambda r: format_table(r["objects"]))
    return 0


def _mechanics_bench_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="smaller sizes (for tests)")
    add_json_flag(p)


def _mechanics_bench_run(args: argparse.Namespace) -> int:
    from drake_push.bench.mechanics import (  # loaded on use: keeps the CLI start-up fast
        format_result,
        run_benchmark,
    )

    emit(run_benchmark(quick=args.quick), args.json, format_result)
    return 0


def _push_grasp_args(parser: argparse.ArgumentParser) -> None:
    add_json_flag(parser)
    add_seed(parser)
    add_runner_options(parser)
    parser.add_argument("--scenes", type=int_in(1, 100_000), default=SCENES_PER_CATEGORY,
                        help="scenes per clutter category (default %(default)s)")
    parser.add_argument("--scenes-dir", default="out/push_grasp_scenes",
                        help="where the generated scenario YAML files go (default %(default)s)")
    parser.add_argument("--clutter", nargs="+", choices=CLUTTER, default=list(CLUTTER))
    parser.add_argument("--rows", action="store_true", help="include the per-scene rows in the JSON")
    parser.add_argument("--directions", type=int, default=None,
                        help="pushing directions searched by both planners (default: the planner's)")
    parser.add_argument("--offsets", type=float, nargs=2, metavar=("MAX", "STEP"), default=None,
                        help="lateral offsets searched by both planners: 0, +-STEP, ... +-MAX (m)")


def _push_grasp_table(out: dict) -> str:
    cols = ["clutter", "sigma", "planner", "scenes", "planned", "thesis_planned", "mean_plan_s",
            "mean_plan_cpu_s", "thesis_mean_s", "max_plan_s", "executed_success_rate"]
    from drake_push.bench.push_grasp import table_2_1  # loaded on use: keeps the CLI start-up fast

    lines = [table_2_1(out["cells"]), "", format_table(out["cells"], cols), ""]
    lines.append(format_goals(out["checks"], push_grasp_not_applicable(out)))
    search = out["search"]
    lines.append(f"search: {search['directions']} directions, offsets {search['offsets']} m, "
                 f"proximal flex {search['proximals']} rad")
    lines.append(f"scenes in {out['scenes_dir']}; wall {out['wall_s']:.1f} s")
    return "\n".join(lines)


def push_grasp_not_applicable(out: dict) -> dict[str, str]:
    """The push-grasp checks a run is too small for: thesis counts are out of the full scene count
    per category, and the execution check needs executed push-grasps."""
    na = {}
    if any(c["scenes"] < SCENES_PER_CATEGORY for c in out["cells"]):
        need = f"--scenes {SCENES_PER_CATEGORY}, the thesis' scenes per category"
        na.update(dict.fromkeys(("full_scene_counts", "tsr_within_2_of_thesis",
                                 "pg_at_least_thesis_pg"), need))
    if all(c["executed_success_rate"] is None for c in out["cells"] if c["planner"] == "pg"):
        na["pg_executed_success_ge_0.95"] = "executed push-grasps"
    return na


def _push_grasp_run(args: argparse.Namespace) -> int:
    from drake_push.bench.push_grasp import (  # loaded on use: keeps the CLI start-up fast
        run_bench,
        search_offsets,
    )
    if args.scenes < 1:
        raise InputError(f"--scenes must be >= 1, got {args.scenes}")
    if args.directions is not None and not 1 <= args.directions <= 360:
        raise InputError(f"--directions must be in [1, 360], got {args.directions}")
    offsets = search_offsets(*args.offsets) if args.offsets else None
    scenes_dir = output_dir(args.scenes_dir, "--scenes-dir")
    out = run_bench(args.scenes, args.seed, scenes_dir, args.workers, args.dask, tuple(args.clutter),
                    args.directions, offsets)
    if not args.rows:
        out.pop("rows")
    emit(out, args.json, _push_grasp_table)
    return 0



def _mpf_args(parser: argparse.ArgumentParser) -> None:
    add_json_flag(parser)
    parser.add_argument("--quick", action="store_true", help="2 runs, 100 particles, 2 resolutions and rates")
    parser.add_argument("--runs", type=int_in(2, 100_000), default=None,
                        help="runs per set-up (default 200)")
    parser.add_argument("--particles", type=int_in(10, 1_000_000), default=None,
                        help="particles per filter (default 500)")
    parser.add_argument("--contact-distance", type=float_in(0.0, 0.05, "m", lo_open=True), default=None,
                        help="m within which a patch reads contact, up to 0.05 (default 0.0005)")
    parser.add_argument("--sensor-error", type=float, default=None,
                        help="false-positive and false-negative rate per patch and reading (default 0)")
    parser.add_argument("-o", "--plot", default=None, metavar="PNG",
                        help="write a figure like thesis Fig. 6.7 (time, resolution, rate) here")
    parser.add_argument("--prior-level", type=int, default=None, choices=(2, 3, 4),
                        help="thesis uncertainty level of the belief at t = 0 (default 3: 2 cm, 0.175 rad)")
    add_seed(parser)
    add_runner_options(parser)


def _mpf_run(args: argparse.Namespace) -> int:
    from drake_push.bench import mpf as mpf_bench  # loaded on use: keeps the CLI start-up fast
    from drake_push.bench.mpf import BenchConfig, run_benchmark  # loaded on use: keeps the CLI start-up fast
    cfg = BenchConfig.quick(args.seed) if args.quick else BenchConfig(seed=args.seed)
    if args.runs is not None:
        if args.runs < 2:
            raise InputError(f"--runs must be >= 2 (for confidence intervals), got {args.runs}")
        cfg = dc.replace(cfg, runs=args.runs)
    if args.particles is not None:
        if args.particles < 10:
            raise InputError(f"--particles must be >= 10, got {args.particles}")
        cfg = dc.replace(cfg, particles=args.particles)
    if args.contact_distance is not None:
        cfg = dc.replace(cfg, contact_distance=args.contact_distance)
    if args.sensor_error is not None:
        if not (0 <= args.sensor_error < 0.5):
            raise InputError(f"--sensor-error must be in [0, 0.5), got {args.sensor_error}")
        cfg = dc.replace(cfg, sensor_error=args.sensor_error)
    if args.prior_level is not None:
        cfg = dc.replace(cfg, prior_level=args.prior_level)
    plot = output_path(args.plot, "--plot", figure=True) if args.plot else None
    out = run_benchmark(cfg, args.workers, args.dask)
    if plot is not None:
        mpf_bench.plot(out, plot)
        out["plot"] = str(plot)
    emit(out, args.json, _mpf_table)
    return 0


#: Particles the update-rate goal is stated for.
MPF_RATE_PARTICLES = 500


def mpf_not_applicable(out: dict) -> dict[str, str]:
    """The MPF goals a run is too small for: the update rate is stated for 500 particles, the
    PF's growth with resolution needs a resolution finer than the default one."""
    config, growth = out["config"], out["pf_growth"]
    na = {}
    if config["particles"] < MPF_RATE_PARTICLES:
        na["mpf_at_least_1000_hz"] = f">= {MPF_RATE_PARTICLES} particles, this run has {config['particles']}"
    if growth["finest_patches"] <= growth["from_patches"]:
        na["pf_rmse_grows_with_resolution"] = (f"a resolution finer than the default "
                                               f"{growth['from_patches']} patches")
    return na


def _mpf_table(out: dict) -> str:
    def rows(key, col):
        return [{col: r[col], "pf_rmse_mm": 1e3 * r["pf_rmse"], "pf_ci95_mm": 1e3 * r["pf_ci95"],
                 "mpf_rmse_mm": 1e3 * r["mpf_rmse"], "mpf_ci95_mm": 1e3 * r["mpf_ci95"],
                 "mpf_minus_pf_mm": 1e3 * r["mpf_minus_pf"], "paired_ci95_mm": 1e3 * r["mpf_minus_pf_ci95"],
                 "pf_starved": r["pf_starved"]} for r in out[key]]

    t = out["rmse_vs_time"]
    stride = max(1, len(t["t"]) // 8)
    time_rows = [{"t_s": t["t"][i], "pf_rmse_mm": 1e3 * t["pf_rmse"][i],
                  "mpf_rmse_mm": 1e3 * t["mpf_rmse"][i]} for i in range(0, len(t["t"]), stride)]
    hz, cpu = out["max_update_hz"], out["max_update_hz_cpu"]
    goals = format_goals(out["goals"], mpf_not_applicable(out))
    g = out["pf_growth"]
    growth = (f"pf rmse from the default resolution ({g['from_patches']} patches) to the finest "
              f"({g['finest_patches']}): {1e3 * g['pf_growth']:+.2f} +- "
              f"{1e3 * g['pf_growth_ci95']:.2f} mm (paired 95%)")
    return "\n\n".join([format_table(time_rows), format_table(rows("rmse_vs_resolution", "patches")),
                        format_table(rows("rmse_vs_rate", "hz")),
                        f"max update rate: pf {hz['pf']:.1f} Hz, mpf {hz['mpf']:.1f} Hz "
                        f"({out['config']['particles']} particles; CPU time: pf "
                        f"{cpu['pf']:.1f} Hz, mpf {cpu['mpf']:.1f} Hz; "
                        f"load average {out['timing_load_average']['mpf']:.2f})", growth, goals])



def _search_args(parser: argparse.ArgumentParser) -> None:
    add_json_flag(parser)
    parser.add_argument("--quick", action="store_true",
                        help=f"{QUICK_SCENES} scenes per n and a 3 cm grid (a smoke run)")
    parser.add_argument("--scenes", type=int_in(2, 100_000), default=None,
                        help=f"scenes per n (default {SCENES}, --quick {QUICK_SCENES})")
    parser.add_argument("--resolution", type=float, default=None,
                        help="target C-space grid step in m (default 0.02, --quick 0.03)")
    parser.add_argument("-o", "--plot", default=None, metavar="PNG",
                        help="write a figure like thesis Fig. 5.7 (and Fig. 5.9) here")
    add_seed(parser)
    add_runner_options(parser)


def _search_run(args: argparse.Namespace) -> int:
    from drake_push.bench import search as search_bench  # loaded on use: keeps the CLI start-up fast
    from drake_push.bench.search import shelf_scene  # loaded on use: keeps the CLI start-up fast
    from drake_push.runner import run_cases  # loaded on use: keeps the CLI start-up fast
    scenes = args.scenes if args.scenes is not None else (QUICK_SCENES if args.quick else SCENES)
    resolution = args.resolution if args.resolution is not None else (0.03 if args.quick else 0.02)
    if scenes < 2:
        raise InputError(f"--scenes must be >= 2, got {scenes}")
    if not 0.005 <= resolution <= 0.2:
        raise InputError(f"--resolution must be in [0.005, 0.2] m, got {resolution}")
    plot = output_path(args.plot, "--plot", figure=True) if args.plot else None
    cases = [search_bench.Case(n, i, args.seed, resolution) for n in SIZES for i in range(scenes)]
    results = run_cases(search_bench.run_scene, cases, workers=args.workers, dask_address=args.dask,
                        desc="search scenes")
    out = {"per_n": search_bench.summarise(results), "shelf40": shelf_scene(40, args.seed, resolution)}
    if plot is not None:
        search_bench.plot(out, plot)
        out["plot"] = str(plot)
    emit(out, args.json, _search_table)
    return 0


def _search_table(out: dict) -> str:
    rows = []
    for r in out["per_n"]:
        for a, s in r["algorithms"].items():
            rows.append({"n": r["n"], "algorithm": a, "E_mean": s["expected_time_mean"],
                         "E_ci95": s["expected_time_ci95"], "plan_s_mean": s["plan_s_mean"],
                         "plan_s_median": s["plan_s_median"]})
    summary = [{"n": r["n"], "scenes": r["scenes"], "greedy_optimal": r["greedy_optimal_fraction"],
                "greedy_worst_ratio": r["greedy_worst_ratio"], "cc_optimal": r["cc_optimal_fraction"],
                "largest_component_mean": r["largest_component_mean"]} for r in out["per_n"]]
    s = out["shelf40"]
    shelf = (f"shelves: {s['objects']} objects, CC {s['cc_plan_s'] * 1e3:.1f} ms, "
             f"largest component {max(s['component_sizes'])}, E(cc) {s['cc_expected_time']:.2f} s"
             f" vs E(greedy) {s['greedy_expected_time']:.2f} s")
    return "\n\n".join([format_table(rows), format_table(summary), shelf])


def _components_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sizes", type=int_in(2, 10_000), nargs="+", default=list(COMPONENT_SIZES),
                        help="object counts, 2 to 10000 (default %(default)s)")
    add_seed(parser)
    add_json_flag(parser)


def _components_run(args: argparse.Namespace) -> int:
    from drake_push.bench.search import components_growth  # loaded on use: keeps the CLI start-up fast
    out = components_growth(tuple(sorted(set(args.sizes))), args.seed)
    emit(out, args.json, lambda o: "\n".join([format_table(o["sizes"]),
                                              f"growth exponent {format_value(o['exponent'])}"
                                              " (1: linear, 2: quadratic)"]))
    return 0


def _rearrangement_args(parser: argparse.ArgumentParser) -> None:
    add_json_flag(parser)
    add_seed(parser)
    add_runner_options(parser)
    parser.add_argument("--random", type=int_in(0, 10_000), default=100, metavar="N",
                        help="scenes in the random set (default %(default)s; 0 leaves it out)")
    parser.add_argument("--runs", type=int_in(1, 100), default=3,
                        help="runs per Table 4.1 scene (default %(default)s)")
    parser.add_argument("--parts", nargs="+", choices=("table", "figures", "random"),
                        default=["table", "figures", "random"], help="which parts to run (default: all)")
    parser.add_argument("-o", "--plot", default=None, metavar="PNG",
                        help="write a figure: planning seconds per action kind and per planner")
    parser.add_argument("--rows", action="store_true", help="add the per-scene rows to the JSON")


def _rearrangement_run(args: argparse.Namespace) -> int:
    from drake_push.bench import rearrangement as bench  # loaded on use: keeps the CLI start-up fast

    plot = output_path(args.plot, "--plot", figure=True) if args.plot else None
    parts = tuple(p for p in args.parts if p != "random" or args.random > 0)
    out = bench.run_bench(random_scenes=args.random, seed0=args.seed, runs=args.runs, workers=args.workers,
                          dask=args.dask, parts=parts)
    rows = out.pop("rows")
    if plot is not None:
        from drake_push.viz.rearrangement_plot import plot_bench  # loaded on use: matplotlib is slow to load

        plot_bench(out, rows, plot, bench.THESIS_TABLE)
        out["plot"] = str(plot)
    if args.rows:
        out["rows"] = rows
    emit(out, args.json, _rearrangement_table)
    return 0


def _rearrangement_table(out: dict) -> str:
    from drake_push.bench.rearrangement import THESIS_TABLE  # loaded on use: keeps the CLI start-up fast

    lines = []
    t = out.get("table_4_1") or {}
    if t:
        rows = [{"planner": p, **{k: v for k, v in t[p].items()},
                 "thesis_total_s": THESIS_TABLE[p]["total_s"]} for p in ("pushing", "pick_and_place")]
        lines += [f"Table 4.1: {t['scenes']} scenes x runs = {t['runs']}, both planners found a plan in "
                  f"{t['both_found']}", format_table(rows),
                  "total_s: mean planning seconds (goto_s, pickup_s, sweep_s, pushgrasp_s: by action kind); "
                  "actions, objects_moved: per plan; execution_s: the plan's duration; thesis_total_s: "
                  "thesis Table 4.1"]
    if out.get("figures"):
        rows = [{"figure": f, "planner": p, **{k: v for k, v in s.items() if k != "reason"}}
                for f, per in out["figures"].items() for p, s in per.items()]
        lines += ["", format_table(rows)]
    if out.get("random"):
        r = out["random"]
        rows = [{"planner": p, **s} for p, s in r["planners"].items()]
        lines += ["", f"random set: {r['scenes']} scenes", format_table(rows)]
    if out.get("goals"):
        lines += ["", format_goals(out["goals"])]
    return "\n".join(lines)


def _feedback_args(parser: argparse.ArgumentParser) -> None:
    add_json_flag(parser)
    add_seed(parser)
    add_runner_options(parser)
    parser.add_argument("--only", choices=("push_grasp", "rearrangement"), default=None,
                        help="run one half only (default: both)")
    parser.add_argument("--scenes", type=int_in(1, 100_000), default=SCENES_PER_CATEGORY,
                        help="push-grasp: scenes per clutter category (default %(default)s)")
    parser.add_argument("--draws", type=int_in(1, 1000), default=3,
                        help="push-grasp: true poses per scene and cell (default %(default)s)")
    parser.add_argument("--cells", nargs="+", metavar="CLUTTER:SIGMA", default=None,
                        help="push-grasp: cells to run, e.g. high:2 none:4 "
                             "(default: high:1 high:2 high:3 none:4 medium:4)")
    parser.add_argument("--capture-fraction", type=float_in(0.0, 1.0, "", lo_open=True), default=None,
                        help="push-grasp: the smallest fraction P of the samples the feedback plan may "
                             "capture (it takes the largest that finds a plan; default 0.3)")
    parser.add_argument("--directions", type=int, default=None,
                        help="push-grasp: pushing directions searched in both modes (default 32)")
    parser.add_argument("--offsets", type=float, nargs=2, metavar=("MAX", "STEP"), default=None,
                        help="push-grasp: lateral offsets searched in both modes: 0, +-STEP, ... +-MAX (m; "
                             "default 0.07 0.01)")
    parser.add_argument("--scenes-dir", default="out/push_grasp_scenes",
                        help="where the generated scenario YAML files go (default %(default)s)")
    parser.add_argument("--fig-draws", type=int_in(0, 1000), default=5,
                        help="rearrangement: Fig. 7.1 draws per P (default %(default)s)")
    parser.add_argument("--random", type=int_in(0, 100), default=4, metavar="N",
                        help="rearrangement: random scenes executed in physics per P (default %(default)s)")
    parser.add_argument("--plan-only", type=int_in(0, 100), default=12, metavar="N",
                        help="rearrangement: further random scenes only planned per P (default %(default)s)")
    parser.add_argument("--rows", action="store_true", help="include the per-draw rows in the JSON")
    parser.add_argument("-o", "--plot", default=None, metavar="PNG",
                        help="write a figure: push-grasp success and executed push, open loop vs feedback;"
                        " rearrangement success, scenes solved and objects moved vs P")


def _feedback_table(out: dict) -> str:
    lines = []
    if "push_grasp" in out:
        pg = out["push_grasp"]
        cols = ["clutter", "sigma", "mode", "scenes", "planned_scenes", "succeeded_scenes", "goal_scenes",
                "thesis_pg_scenes", "success_rate", "push_distance_mean", "push_distance_paired_mean",
                "execution_s_mean", "plan_s_mean",
                "replans_mean"]
        lines += [f"push-grasp with contact feedback (P = {pg['capture_fraction']:g}, {pg['draws']} draws "
                  "per scene, Drake physics)", format_table(pg["cells"], cols), "",
                  format_goals(pg["checks"]),
                  f"search: {pg['search']['directions']} directions, offsets {pg['search']['offsets']} m; "
                  f"wall {pg['wall_s']:.1f} s"]
    r = out.get("rearrangement") or {}
    if r.get("rows"):
        lines += ["", f"rearrangement with feedback, random set: {len(r['random_scenes'])} scenes executed, "
                  f"{len(r['plan_only_scenes'])} planned only", format_table(r["rows"])]
    f = r.get("fig7_1") or {}
    if f:
        rows = [{"P": p, **{k: v for k, v in s.items() if k != "P"}} for p, s in f["per_P"].items()]
        fb = format_value(f["feedback_moves_B_fraction"])
        cons = format_value(f["conservative_moves_B_fraction"])
        lines += ["", f"Fig. 7.1: B moved in {fb} of the draws with feedback (P = {f['feedback_P']}), "
                  f"{cons} conservative (P = 1)", format_table(rows)]
    return "\n".join(lines)


def _feedback_run(args: argparse.Namespace) -> int:
    from drake_push.bench import feedback_push_grasp as pg_bench  # loaded on use: keeps the CLI start-up fast

    plot = output_path(args.plot, "--plot", figure=True) if args.plot else None
    cells = pg_bench.parse_cells(args.cells)
    out: dict = {}
    if args.only != "rearrangement":
        scenes_dir = output_dir(args.scenes_dir, "--scenes-dir")
        fraction = pg_bench.BENCH_CAPTURE_FRACTION if args.capture_fraction is None else args.capture_fraction
        from drake_push.bench.push_grasp import search_offsets  # loaded on use

        if args.directions is not None and not 1 <= args.directions <= 360:
            raise InputError(f"--directions must be in [1, 360], got {args.directions}")
        directions = pg_bench.SEARCH_DIRECTIONS if args.directions is None else args.directions
        offsets = search_offsets(*(args.offsets or pg_bench.SEARCH_OFFSETS))
        pg = pg_bench.run_bench(args.scenes, args.seed, scenes_dir, args.workers, args.dask, cells,
                                args.draws, fraction, n_directions=directions, offsets=offsets)
        if not args.rows:
            pg.pop("rows")
        out["push_grasp"] = pg
    if args.only != "push_grasp":
        from drake_push.bench.feedback_rearrangement import run_feedback_rearrangement  # loaded on use

        part = run_feedback_rearrangement(fig_draws=args.fig_draws, random_scenes=args.random,
                                          plan_only_scenes=args.plan_only, seed=args.seed,
                                          workers=args.workers, dask=args.dask)
        runs = part.pop("_runs")
        if args.rows:
            part["runs"] = runs
        out["rearrangement"] = part
    if plot is not None:
        from drake_push.viz.feedback_plot import plot_feedback  # loaded on use: matplotlib is slow to load

        out["plot"] = str(plot_feedback(out, plot))
    emit(out, args.json, _feedback_table)
    return 0

COMMANDS = [
    Command("mechanics", "batched push simulation throughput and speed-up over Drake's "
            "contact simulation", _mechanics_bench_args, _mechanics_bench_run, group="bench"),
    Command(name="push-grasp", group="bench", help="thesis Table 2.1: push-grasp vs uncertainty TSR",
            add_arguments=_push_grasp_args, run=_push_grasp_run),
    Command("clutter", "thesis ch. 3: clutter-grasp vs push-grasp vs static grasp on random scenes",
            _clutter_bench_args, _clutter_bench_run, group="bench"),
    Command("trajectory-db", "build (or load) the per-object trajectory databases; build time and size",
            _trajectory_db_args, _trajectory_db_run, group="bench"),
    Command(name="search", group="bench",
            help="object search: greedy / A* / CC / random on random table scenes",
            add_arguments=_search_args, run=_search_run),
    Command(name="components", group="bench",
            help="object search: CC's planning time on n independent objects and its growth in n",
            add_arguments=_components_args, run=_components_run),
    Command(name="rearrangement", group="bench",
            help="thesis ch. 4: pushing vs pick-and-place rearrangement (Table 4.1, figures, random set)",
            add_arguments=_rearrangement_args, run=_rearrangement_run),
    Command(name="feedback", group="bench",
            help="thesis ch. 6.1 / 7: push-grasp and rearrangement with feedback vs open loop "
                 "(Drake physics)",
            add_arguments=_feedback_args, run=_feedback_run),
    Command(name="mpf", group="bench",
            help="manifold vs conventional particle filter (thesis Fig. 6.7)",
            add_arguments=_mpf_args, run=_mpf_run),
]
