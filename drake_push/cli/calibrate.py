"""``drake-push calibrate ...``: fit the push model to a user's own pushes."""

from __future__ import annotations

import argparse

from drake_push.cli.common import Command, add_json_flag, add_seed, emit, float_in, int_in
from drake_push.core.paths import output_path

#: Most bootstrap replicates a calibration takes (each is one more fit).
MAX_BOOTSTRAP = 10_000


def _pushes_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="pushes of one object on one surface: .npz or "
                   ".csv (format in docs/calibration.md; metres, radians)")
    p.add_argument("--object", required=True, metavar="TYPE",
                   help="the object type (models/objects.yaml) whose outline was pushed")
    p.add_argument("-o", "--output", default=None, metavar="YAML",
                   help="write the calibrated parameters and intervals here")
    p.add_argument("--radius", type=float_in(0.0, 0.1, "m", lo_open=True), default=None,
                   help="probe radius (m, up to 0.1), if the file has none")
    p.add_argument("--bootstrap", type=int_in(0, MAX_BOOTSTRAP), default=30,
                   help=f"bootstrap replicates for the intervals, 0 to {MAX_BOOTSTRAP} (default %(default)s)")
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

    output = output_path(args.output, "-o") if args.output else None
    footprint = object_type(args.object).footprint()
    pushes = load_pushes(args.file, args.radius)
    cal = calibrate(footprint, pushes, bootstrap=args.bootstrap, seed=args.seed,
                    fit_mu=not args.fix_mu)
    doc = calibration_document(cal, args.object, str(args.file))
    if output is not None:
        doc["written"] = str(save_calibration(output, doc))
    emit(doc, args.json, _table)
    return 0


COMMANDS = [
    Command("pushes", "calibrate the push model (centre of friction, limit surface c, pusher "
            "friction mu_c, with bootstrap intervals) from a file of real probe pushes",
            _pushes_args, _pushes_run, group="calibrate"),
]
