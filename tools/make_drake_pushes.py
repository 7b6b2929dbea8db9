"""Write probe pushes of an object type simulated in Drake's contact simulation
(``validation.probe_pushes``) as a ``drake-push calibrate pushes`` CSV: calibration data
from the world that ``drake-push validate capture`` checks the planners in.

    .venv/bin/python tools/make_drake_pushes.py OBJECT [--pushes N] [--mu-c MU] [--seed S] -o OUT.csv
"""

from __future__ import annotations

import argparse

from drake_push.mechanics.calibration import save_pushes_csv
from drake_push.validation.probe_pushes import drake_probe_pushes


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("object")
    p.add_argument("--pushes", type=int, default=30)
    p.add_argument("--mu-c", type=float, default=0.45, help="probe-object friction in Drake")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("-o", "--output", required=True)
    args = p.parse_args()
    pushes = drake_probe_pushes(args.object, args.pushes, args.mu_c, args.seed, args.workers)
    save_pushes_csv(args.output, pushes)
    print(args.output)


if __name__ == "__main__":
    main()
