"""Scenario files: the typed YAML description of a world and a task, and its resolution into the
world model that the planners read (:class:`drake_push.core.world.WorldModel`)."""

from drake_push.scenario.resolve import build_world, load_world
from drake_push.scenario.schema import Scenario, load_scenario, loads_scenario

__all__ = ["Scenario", "build_world", "load_scenario", "load_world", "loads_scenario"]
