"""``drake-push validate ...``: predictions against real data and Drake's physics."""

from __future__ import annotations

import argparse

from drake_push.cli.common import Command, add_json_flag, add_runner_options, add_seed, emit, float_in, int_in
from drake_push.core.errors import InputError
from drake_push.core.paths import MCUBE_ENV, SHARED_ENV, mcube_dir, output_dir, output_path
from drake_push.validation.scenes import N_VALIDATION
from drake_push.viz.tables import format_fields, format_table, format_value


def _capture_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--object", default="juice_bottle")
    parser.add_argument("--distance", type=float, default=0.1, help="push distance (m, default %(default)s)")
    parser.add_argument("--plot", default=None, help="write a Fig. 2.5a-like figure here")
    parser.add_argument("--calibration", default=None, metavar="YAML",
                        help="a 'calibrate pushes' file of the object: its calibrated region, mu_c drawn "
                             "in its calibrated interval")
    add_json_flag(parser)
    add_seed(parser)
    add_runner_options(parser)


def _capture_run(args: argparse.Namespace) -> int:
    from drake_push.validation.capture import validate_capture  # loaded on use: keeps the CLI start-up fast
    if not 0 < args.distance <= 1.0:
        raise InputError(f"--distance must be in (0, 1] m, got {args.distance}")
    plot = output_path(args.plot, "--plot", figure=True) if args.plot else None
    out = validate_capture(args.object, args.distance, seed=args.seed, workers=args.workers, dask=args.dask,
                           plot=plot, calibration=args.calibration)
    emit(out, args.json, format_fields)
    return 0



def _clutter_args(p: argparse.ArgumentParser) -> None:
    add_json_flag(p)
    add_seed(p)
    add_runner_options(p)
    p.add_argument("--scenes", type=int_in(1, 100_000), default=N_VALIDATION,
                   help="scenes to execute (default %(default)s)")
    p.add_argument("--scenes-dir", default="out/clutter_scenes")
    p.add_argument("--any", action="store_true",
                   help="also scenes whose grasp pushes no obstacle (default: only those that shove one)")
    p.add_argument("--rows", action="store_true", help="add per-scene rows to the JSON")


def _clutter_table(out: dict) -> str:
    rows = [{"scene": r["scene"], "target_grasped": r["target_grasped"], "moved": ",".join(r["moved"]),
             "max_err_mm": max(r["obstacle_err_mm"].values(), default=0.0)} for r in out["_rows"]]
    return "\n".join([format_table(rows), f"target grasped in {out['target_grasped']} of {out['scenes']}",
                      f"obstacle error mean {format_value(out['obstacle_err_mm_mean'])} mm, "
                      f"max {format_value(out['obstacle_err_mm_max'])} mm",
                      f"(pushed obstacles only: mean {format_value(out['_moved_err_mm_mean'])} mm)",
                      "max_err_mm: the largest final-position error of an obstacle in the scene, "
                      "predicted vs Drake physics (mm)"])


def _clutter_run(args: argparse.Namespace) -> int:
    from drake_push.validation.clutter import validate_clutter  # loaded on use: keeps the CLI start-up fast
    scenes_dir = output_dir(args.scenes_dir, "--scenes-dir")
    out = validate_clutter(args.scenes, args.seed, scenes_dir, args.workers, args.dask,
                           pushing_only=not args.any)
    if args.json:
        keep = {k: v for k, v in out.items() if not k.startswith("_")}
        if args.rows:
            keep["rows"] = out["_rows"]
            keep["pushed_obstacle_err_mm_mean"] = out["_moved_err_mm_mean"]
        emit(keep, True)
    else:
        emit(out, False, _clutter_table)
    return 0



def _rearrangement_args(p: argparse.ArgumentParser) -> None:
    add_json_flag(p)
    add_seed(p)
    add_runner_options(p)
    p.add_argument("--draws", type=int_in(1, 1000), default=3,
                   help="executions of each plan, each with fresh true poses and frictions "
                   "(default %(default)s)")
    p.add_argument("--squeeze", type=float_in(0.0, 1.2, "rad"), default=0.0,
                   help="close the hand this much further than the plan's closed preshape (rad; default "
                   "%(default)s: the plan as is; a real BarrettHand closes on until its fingers stall)")
    p.add_argument("--rows", action="store_true", help="add per-plan rows to the JSON")


def _rearrangement_table(out: dict) -> str:
    rows = [{"scene": r["scene"], "planner": r["planner"], "planned": r["planned"],
             "succeeded": f"{sum(e['ok'] for e in r['executions'])}/{len(r['executions'])}"
             if r["planned"] else "-", "actions": ", ".join(r.get("actions", []))} for r in out["_rows"]]
    lines = [format_table(rows), f"{out['succeeded']} of {out['executions']} executions of {out['plans']} "
             f"plans succeeded (success rate {format_value(out['success_rate'])})"]
    lines += [f"  {f['scene']} {f['planner']} draw {f['draw']}: {f['action']}: {f['why']}"
              for f in out["failures"]]
    return "\n".join(lines)


def _rearrangement_run(args: argparse.Namespace) -> int:
    from drake_push.validation.rearrangement import (  # loaded on use: keeps the CLI start-up fast
        validate_rearrangement,
    )
    out = validate_rearrangement(args.draws, args.seed, args.workers, args.dask, squeeze=args.squeeze)
    if args.json:
        keep = {k: v for k, v in out.items() if not k.startswith("_")}
        if args.rows:
            keep["rows"] = out["_rows"]
        emit(keep, True)
    else:
        emit(out, False, _rearrangement_table)
    return 0


_MCUBE_COLS = ("surface", "shape", "speed_mm_s", "n", "pos_err_mm", "ori_err_deg",
         "zhou_quadratic_pos_err_mm", "zhou_quadratic_ori_err_deg", "zhou_poly4_pos_err_mm",
         "zhou_poly4_ori_err_deg")


def _mcube_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("directory", metavar="DIR", nargs="?", default=None,
                   help="an MCube push directory (shapes.json + records/*.npz; the MIT MCube "
                   "pushing dataset with Zhou's evaluation logs), e.g. ../shared/data/mcube_push "
                   f"from the repository root (default: ${MCUBE_ENV}, else "
                   f"${SHARED_ENV}/data/mcube_push, else ../shared/data/mcube_push beside the "
                   "repository)")
    p.add_argument("--limit", type=int_in(1, None), default=None,
                   help="only the first N records of each file (quick check)")
    p.add_argument("--limit-surface", choices=("ellipsoid", "exact"), default="ellipsoid",
                   help="the model's ellipsoidal limit surface (default) or the exact one of "
                   "the same uniform pressure (slower; separates the ellipsoid's error)")
    p.add_argument("--calibrate", type=float, default=None, metavar="FRACTION",  # (0, 1): checked first
                   help="calibrate the model on a seeded random FRACTION of each group's records "
                   "and report errors (ours and Zhou's) on the others only")
    p.add_argument("--bootstrap", type=int_in(0, 10_000), default=None,
                   help="with --calibrate: bootstrap replicates for the parameter intervals "
                   "(default 30)")
    p.add_argument("--plot", default=None, help="with --calibrate: also compute the test error at "
                   "training fractions 0.02-0.5 and draw the curve in this file")
    add_seed(p)
    add_json_flag(p)


def _mcube_table(result: dict) -> str:
    o = result["overall"]
    ratio = (f"ours / Zhou quadratic: position {o['pos_err_mm'] / o['zhou_quadratic_pos_err_mm']:.3f}"
             f", orientation {o['ori_err_deg'] / o['zhou_quadratic_ori_err_deg']:.3f}")
    return "\n".join([format_table([*result["groups"], o], _MCUBE_COLS), "", ratio,
                      f"{result['seconds']:.2f} s"])


def _calibration_table(result: dict) -> str:
    cal = result["calibration"]
    rows = []
    for p in cal["params"]:
        row = {k: p[k] for k in ("surface", "shape", "speed_mm_s", "train_records")}
        for name in ("centre_x_mm", "centre_y_mm", "c_ratio", "mu_c"):
            v = p[name]
            row[name] = f"{v['value']:.3g} [{v['low']:.3g}, {v['high']:.3g}]"
        rows.append(row)
    lines = [_mcube_table(result), "",
             f"calibrated on {cal['train_records']} records ({cal['fraction']:g} of each group), "
             f"tested on {cal['test_records']}; calibration {cal['seconds']:.1f} s; "
             f"{cal['interval_level']:.0%} bootstrap intervals ({cal['bootstrap']} replicates):",
             format_table(rows)]
    if "curve" in result:
        lines += ["", "test error vs training fraction:", format_table(result["curve"]),
                  f"figure: {result['figure']}"]
    return "\n".join(lines)


def _mcube_run(args: argparse.Namespace) -> int:
    from drake_push.validation.mcube import (  # loaded on use: keeps the CLI start-up fast
        CV_BOOTSTRAP,
        cross_validate,
        validate,
    )

    if args.directory is None:
        args.directory = mcube_dir()
    if args.calibrate is None:
        if args.plot is not None or args.bootstrap is not None:
            raise InputError("--plot and --bootstrap need --calibrate FRACTION")
        emit(validate(args.directory, args.limit, args.limit_surface), args.json, _mcube_table)
        return 0
    if args.limit_surface != "ellipsoid":
        raise InputError("--calibrate calibrates the ellipsoidal model; drop --limit-surface")
    plot = output_path(args.plot, "--plot", figure=True) if args.plot else None
    boot = CV_BOOTSTRAP if args.bootstrap is None else args.bootstrap
    emit(cross_validate(args.directory, args.calibrate, args.seed, args.limit, boot, plot),
         args.json, _calibration_table)
    return 0


def _physics_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="fewer cases (for tests)")
    add_json_flag(p)


def _physics_run(args: argparse.Namespace) -> int:
    from drake_push.validation.physics import (  # loaded on use: keeps the CLI start-up fast
        format_result,
        run_physics_check,
    )

    emit(run_physics_check(quick=args.quick), args.json, format_result)
    return 0


COMMANDS = [
    Command("mcube", "simulate every real MCube probe push in DIR and compare with the "
            "measured final poses and Zhou's fitted models", _mcube_args, _mcube_run,
            group="validate"),
    Command("physics", "push cylinders and boxes in Drake's MultibodyPlant and in our "
            "quasi-static model; compare final poses and wall time", _physics_args,
            _physics_run, group="validate"),
    Command(name="capture", group="validate",
            help="capture region vs pushes in Drake's contact simulation (thesis Fig. 2.5)",
            add_arguments=_capture_args, run=_capture_run),
    Command("clutter", "execute clutter-grasps in Drake physics with every object free",
            _clutter_args, _clutter_run, group="validate"),
    Command("rearrangement", "execute the rearrangement benchmark's plans (thesis ch. 4) in Drake "
            "physics with every object free, from true poses and frictions drawn from their uncertainty",
            _rearrangement_args, _rearrangement_run, group="validate"),
]
