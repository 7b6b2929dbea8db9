"""The demos, one module per scenario kind, and the registry that picks one for a scenario.

This module stays light (the command line reads the default scenario from it at start-up);
the demos themselves are imported when one runs.

Layer 5 (application): imports any layer below the command line.
"""

import importlib
from pathlib import Path

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.world import WorldModel
from drake_push.scenario.resolve import load_world


def scenario_name(world: WorldModel, source: str | Path | None) -> str:
    """How errors name the scenario: its file's name, else the scenario's own name."""
    return Path(source).name if source is not None else (world.scenario.name or "<scenario>")


#: `make demo` / `drake-push demo`: a push-grasp under pose uncertainty in high clutter.
DEFAULT_SCENARIO = DIAGRAMS_DIR / "push_grasp_clutter.yaml"

#: The demos a scenario can ask for with ``task.demo``: name -> "module:function". Each function takes
#: (world, html path, meshcat=None, *, source=scenario path) and returns a summary (dataclass or dict).
DEMOS: dict[str, str] = {
    "straight_push": "drake_push.demos.straight_push:run_demo",
    "push_grasp": "drake_push.demos.push_grasp:run_push_grasp_demo",
    "mpf": "drake_push.demos.mpf:run_mpf_demo",
    "search": "drake_push.demos.search:run_search_demo",
    "clutter_grasp": "drake_push.demos.clutter_grasp:run_clutter_demo",
    "rearrangement": "drake_push.demos.rearrangement:run_rearrangement_demo",
    "feedback_rearrangement": "drake_push.demos.feedback_rearrangement:run_feedback_rearrangement_demo",
    "feedback_push_grasp": "drake_push.demos.feedback_push_grasp:run_feedback_push_grasp_demo",
}


def demo_for(world: WorldModel, source: str | Path | None = None) -> str:
    """The demo a world's scenario runs: ``task.demo``, else inferred from what its task names.
    ``source``: the scenario file, for naming in errors."""
    task = world.scenario.task
    where = scenario_name(world, source)
    if task.demo is not None:
        if task.demo not in DEMOS:
            raise InputError(f"{where}: task.demo: unknown demo {task.demo!r} (known: {', '.join(DEMOS)})")
        return task.demo
    if task.grasp_target is not None:
        return "push_grasp"
    if task.push is not None:
        return "straight_push"
    if task.rearrange is not None:
        return "rearrangement"
    raise InputError(f"{where}: task: names nothing to demonstrate"
                     " (give task.push, task.grasp_target, task.rearrange or task.demo)")


def run_any_demo(scenario_path: str | Path, html_path: str | Path, meshcat=None):
    """Loads the scenario once, runs its demo (see :func:`demo_for`) and returns its summary."""
    world = load_world(scenario_path)
    module, function = DEMOS[demo_for(world, scenario_path)].split(":")
    demo = getattr(importlib.import_module(module), function)
    return demo(world, html_path, meshcat, source=scenario_path)
