"""``drake-push scenario check FILE``: validate a scenario and summarise its world;
``drake-push scenario plot FILE -o F.png``: draw it from above."""

import argparse

from drake_push.cli.common import Command, add_json_flag, emit
from drake_push.core.paths import output_path
from drake_push.viz.tables import format_table


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario YAML file")
    add_json_flag(parser)


def _run(args: argparse.Namespace) -> int:
    from drake_push.scenario.resolve import load_world  # loaded on use: keeps the CLI start-up fast

    world = load_world(args.scenario)
    rows = [
        {"name": o.name, "type": o.type.name, "support": o.support.name,
         "x": round(float(o.pose[0]), 4), "y": round(float(o.pose[1]), 4),
         "theta_deg": round(float(o.pose[2]) * 57.29577951308232, 2),
         "movable": o.movable, "graspable": o.type.graspable}
        for o in world.objects.values()
    ]
    result = {"scenario": args.scenario, "valid": True, "objects": rows,
              "supports": list(world.supports), "immovable_boxes": len(world.boxes)}
    emit(result, args.json, lambda r: f"{r['scenario']}: valid\n" + format_table(r["objects"]))
    return 0


def _plot_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario YAML file")
    parser.add_argument("-o", "--output", default="out/scenario.png",
                        help="figure to write (.png, .pdf or .svg; default %(default)s)")
    add_json_flag(parser)


def _plot_run(args: argparse.Namespace) -> int:
    from drake_push.scenario.resolve import load_world  # loaded on use: keeps the CLI start-up fast
    from drake_push.viz.scenario_plot import plot_scenario  # loaded on use: keeps the CLI start-up fast

    figure = output_path(args.output, "-o", figure=True)
    world = load_world(args.scenario)
    out = {"scenario": args.scenario, **plot_scenario(world, figure)}
    emit(out, args.json, lambda r: f"wrote {r['figure']}: {r['supports']} supports, {r['objects']} objects, "
                                   f"{r['obstacles']} obstacles; task: {', '.join(r['task']) or 'none'}")
    return 0


COMMANDS = [Command(name="check", group="scenario", help="validate a scenario file",
                    add_arguments=_add_arguments, run=_run),
            Command(name="plot", group="scenario", help="draw a scenario from above: supports, objects "
                    "with their uncertainty, obstacles, the task", add_arguments=_plot_arguments,
                    run=_plot_run)]
