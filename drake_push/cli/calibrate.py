"""``drake-push calibrate ...``: fit the push model to a user's own pushes."""

from __future__ import annotations

import argparse

from drake_push.cli.common import Command, add_json_flag, add_seed, emit
from drake_push.core.errors import InputError


def _pushes_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="pushes of one object on one surface: .npz or "
                   ".csv (format in docs/calibration.md; metres, radians)")
    p.add_argument("--object", required=True, metavar="TYPE",
                   help="the object type (models/objects.yaml) whose outline was pushed")
    p.add_argument("-o", "--output", default=None, metavar="YAML",
                   help="write the calibrated parameters and intervals here")
    p.add_argument("--radius", type=float, default=None,
                   help="probe radius (m), if the file has none")
    p.add_argument("--bootstrap", type=int, default=30,
                   help="bootstrap replicates for the intervals (default %(default)s)")
    p.add_argument("--fix-mu", action="store_true",
                   help="keep the file's mu (or 0.25) instead of fitting the pusher friction")
    add_seed(p)
    add_json_flag(p)


def _table(doc: dict) -> str:
    lines = [f"{doc['object']}: {doc['n_pushes']} pushes from {doc['source']}"]
    lo = round(100 * doc["interval_level"])
    for name, value in doc["parameters"].items():
        a, b = doc["intervals"].get(name, (float("nan"), float("nan")))
        lines.append(f"  {name:12s} {value:10.4g}   {lo}% interval [{a:.4g}, {b:.4g}]")
    e = doc["train_errors"]
    lines.append(f"  mean error on these pushes: {e['pos_err_mm']:.2f} mm, {e['ori_err_deg']:.2f} deg "
                 f"(uncalibrated {e['pos_err_mm_default']:.2f} mm, {e['ori_err_deg_default']:.2f} deg)")
    if doc.get("written"):
        lines.append(f"written to {doc['written']}")
    return "\n".join(lines)


def _pushes_run(args: argparse.Namespace) -> int:
    from drake_push.core.objects import object_type  # loaded on use: keeps the CLI start-up fast
    from drake_push.mechanics.calibration import (  # loaded on use: keeps the CLI start-up fast
        calibrate,
        calibration_document,
        load_pushes,
        save_calibration,
    )

    if args.bootstrap < 0:
        raise InputError(f"--bootstrap must be >= 0, got {args.bootstrap}")
    footprint = object_type(args.object).footprint()
    pushes = load_pushes(args.file, args.radius)
    cal = calibrate(footprint, pushes, bootstrap=args.bootstrap, seed=args.seed,
                    fit_mu=not args.fix_mu)
    doc = calibration_document(cal, args.object, str(args.file))
    if args.output:
        save_calibration(args.output, doc)
        doc["written"] = args.output
    emit(doc, args.json, _table)
    return 0


COMMANDS = [
    Command("pushes", "calibrate the push model (centre of friction, limit surface c, pusher "
            "friction mu_c, with bootstrap intervals) from a file of real probe pushes",
            _pushes_args, _pushes_run, group="calibrate"),
]
