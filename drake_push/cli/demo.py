"""``drake-push demo [SCENARIO] --html FILE``: run a scenario's demo and write a Meshcat replay."""

import argparse
import dataclasses as dc
import sys

from drake_push import DIAGRAMS_DIR
from drake_push.cli.common import Command, add_json_flag, emit
from drake_push.core.paths import output_path


def _add_arguments(parser: argparse.ArgumentParser) -> None:
    from drake_push.demos import DEFAULT_SCENARIO  # loaded on use: keeps the CLI start-up fast
    parser.add_argument("scenario", nargs="?", default=None,
                        help=f"scenario YAML (default: {DEFAULT_SCENARIO.relative_to(DIAGRAMS_DIR.parent)})")
    parser.add_argument("--html", default="out/demo.html", help="replay file to write (default %(default)s)")
    add_json_flag(parser)


def _table(r: dict) -> str:
    if "path_steps" not in r:  # another demo's summary: list its fields
        return _summary_lines(r)
    return "\n".join([
        f"scenario     {r['scenario']}",
        f"objects      {r['objects']}",
        f"plan         straight push, {r['path_steps']} IK waypoints in {r['planning_s']:.2f} s",
        f"contact      {', '.join(r['contacts_at_end']) or 'none'} at the end of the push",
        f"simulated    {r['sim_seconds']:.2f} s of motion, {r['mode']} (wall {r['wall_s']:.1f} s)",
        f"outcome      {_push_outcome(r)}",
        f"target       {_target_line(r)}",
        "moved        " + _moved(r),
        f"replay       {r['html']}  (open it in a browser; works offline)",
    ])


def _push_outcome(r: dict) -> str:
    """What the straight push did, in words: it stops at the first contact."""
    contacts = r["contacts_at_end"]
    if contacts:  # "hand_body-object" pairs: name what the hand touched
        touched = sorted({b for pair in contacts for b in pair.split("-") if not b.startswith("bh_")})
        return f"pushed until contact with {', '.join(touched) or 'the hand'}; the hand stops there"
    return "pushed the full distance without touching anything"


def _target_line(r: dict) -> str:
    """The push's success as the simulation measured it (physics) or as replayed (kinematic)."""
    planned, name = r.get("target_planned_mm", 0.0), r.get("target") or "target"
    if r["mode"] != "physics":
        return (f"{name}: not simulated (kinematic mode replays the plan; object_mode: physics"
                f" pushes it {planned:.0f} mm past first contact)")
    if r["success"]:
        moved = r["object_displacement_mm"].get(name, 0.0)
        return f"{name}: moved {moved:.0f} mm, as planned ({planned:.0f} mm past first contact)"
    return f"{name}: FAILED: {r['reason']}"


def _moved(r: dict) -> str:
    moved = [f"{k} {v:.0f} mm" for k, v in r["object_displacement_mm"].items() if v > 0.5]
    if moved:
        return ", ".join(moved)
    if r["mode"] == "kinematic":
        return "no object (kinematic mode: objects stay where the scenario puts them)"
    return "no object more than 0.5 mm (the hand stopped at contact)"


def _target_grasped(value: bool | None, mode: str) -> str:
    if value is None:
        return (f"not checked ({mode} mode replays the planned, predicted motion; "
                "object_mode: physics simulates the grasp and checks it)")
    return "yes: the target ended in the hand's grasp region" if value else \
        "NO: the target did not end in the hand's grasp region"


def _summary_lines(r: dict) -> str:
    """Fields one per line; a list of records becomes an indented table."""
    from drake_push.viz.tables import (  # loaded on use: keeps the CLI start-up fast
        format_table,
        format_value,
    )

    lines = []
    for key, value in r.items():
        if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            flat = [{k: (f"{v:.3g}" if isinstance(v, float) else v) for k, v in row.items()
                     if not isinstance(v, list | dict) or len(str(v)) < 40} for row in value]
            lines.append(f"{key}:")
            lines += ["  " + line for line in format_table(flat).splitlines()]
        elif key == "target_grasped":
            lines.append(f"{key:24s} {_target_grasped(value, r.get('mode', 'kinematic'))}")
        else:
            lines.append(f"{key:24s} {value:.3g}" if isinstance(value, float)
                         else f"{key:24s} {format_value(value)}")
    return "\n".join(lines)


def _run(args: argparse.Namespace) -> int:
    from drake_push.demos import DEFAULT_SCENARIO, run_any_demo  # loaded on use: keeps the CLI start-up fast
    scenario = args.scenario or DEFAULT_SCENARIO
    html = output_path(args.html, "--html")
    result = run_any_demo(scenario, html)
    out = result if isinstance(result, dict) else {  # fields marked json=False hold objects, not figures
        f.name: getattr(result, f.name) for f in dc.fields(result) if f.metadata.get("json", True)}
    emit(out, args.json, _table)
    sys.stdout.flush()
    return 1 if out.get("success") is False else 0  # a run that did not do what was planned


COMMANDS = [Command(name="demo", help="run a scenario and write a Meshcat replay",
                    add_arguments=_add_arguments, run=_run)]
