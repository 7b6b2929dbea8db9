"""What the demos share: naming the scenario in errors, the task fields they need, the straight
push's motion, and starting and advancing a recorded simulation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from drake_push.core.errors import InputError
from drake_push.core.world import WorldModel
from drake_push.planning.straight_push import (  # noqa: F401 (the demos' names for them)
    STRAIGHT_APPROACH_S,
    STRAIGHT_HOLD_S,
    straight_push_motion,
)
from drake_push.station import Station
from drake_push.systems import ObjectPositionsOverride
from drake_push.viz.meshcat_replay import Caption, recording


def grasp_target(world: WorldModel, where: str) -> str:
    """The scenario's ``task.grasp_target``; an InputError if it names none."""
    target = world.scenario.task.grasp_target
    if target is None:
        raise InputError(f"{where}: task.grasp_target: this scenario names no object to grasp")
    return target


def start_arm(simulator: Simulator, station: Station, q_arm: np.ndarray) -> None:
    """Physics mode: the plant's arm starts at ``q_arm`` (where the plan starts), not at zero."""
    if station.mode == "physics":
        context = station.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        station.plant.SetPositions(context, station.robot.arm, q_arm)


def run_recorded(simulator: Simulator, meshcat: Meshcat, t_end: float, html: str | Path,
                 caption: Caption | None = None) -> Path:
    """Advance ``simulator`` to ``t_end`` (s) while recording Meshcat; write the replay (with
    ``caption``) to ``html``."""
    with recording(meshcat, html, caption) as replay:
        simulator.AdvanceTo(t_end)
    return replay.path


def route_object_positions(builder, station: Station, positions_port) -> None:
    """Connects ``positions_port`` (every object's 7 free-body positions) through an
    :class:`ObjectPositionsOverride` into the kinematic station's geometry poses: its planar
    ``object_poses`` sit at the start heights, and lifted or set-down objects need full poses."""
    assembler = builder.GetMutableSubsystemByName("plant_positions")
    to_pose = builder.GetMutableSubsystemByName("positions_to_poses")
    builder.Disconnect(assembler.GetOutputPort("plant_positions"), to_pose.get_input_port())
    override = builder.AddNamedSystem("object_positions_override",
                                      ObjectPositionsOverride(station.plant, station.object_names))
    builder.Connect(assembler.GetOutputPort("plant_positions"), override.GetInputPort("plant_positions"))
    builder.Connect(positions_port, override.GetInputPort("object_positions"))
    builder.Connect(override.GetOutputPort("plant_positions"), to_pose.get_input_port())
