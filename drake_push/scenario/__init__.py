"""Scenario files: the typed YAML description of a world and a task, and its resolution into the
world model that the planners read (:class:`drake_push.core.world.WorldModel`).

Layer 4 (beside ``systems``): uses Drake's systems config types, so nothing in layers 1-3 imports
it; they read the resolved world model.
"""

from drake_push.scenario.resolve import build_world, load_world
from drake_push.scenario.schema import Scenario, load_scenario, loads_scenario

__all__ = ["Scenario", "build_world", "load_scenario", "load_world", "loads_scenario"]
