"""``drake-push plot ...``: figures."""

from __future__ import annotations

import argparse

from drake_push.cli.common import Command, add_json_flag, emit, float_in
from drake_push.core.paths import output_path


def _plot_capture_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("object", help="a rotationally symmetric object type, e.g. juice_bottle")
    parser.add_argument("--distances", type=float_in(0, 1, "m", lo_open=True), nargs="+",
                        default=[0.05, 0.1, 0.2, 0.4], help="push distances, in (0, 1] m")
    parser.add_argument("-o", "--output", default="out/capture.png")
    parser.add_argument("--box", default="poptart_box", help="object of panel (d) (default %(default)s)")
    add_json_flag(parser)


def _plot_capture_table(r: dict) -> str:
    from drake_push.viz.tables import format_fields  # loaded on use: keeps the CLI start-up fast
    return f"wrote {r['figure']}\n" + format_fields({k: v for k, v in r.items() if k != "figure"})


def _plot_capture_run(args: argparse.Namespace) -> int:
    from drake_push.viz.capture_plot import plot_capture  # loaded on use: keeps the CLI start-up fast
    figure = output_path(args.output, "-o", figure=True)
    out = plot_capture(args.object, args.distances, figure, args.box)
    emit(out, args.json, _plot_capture_table)
    return 0


COMMANDS = [
    Command(name="capture", group="plot", help="capture-region figure (thesis Fig. 2.3 b-d)",
            add_arguments=_plot_capture_args, run=_plot_capture_run),
]
