"""What the demos share: naming the scenario in errors, the task fields they need, the straight
push's motion, the estimates a planner system starts from, objects pushed in a kinematic diagram,
and starting and advancing a recorded simulation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource, MatrixGain

from drake_push.core.errors import InputError
from drake_push.core.uncertainty import object_samples
from drake_push.core.world import WorldModel
from drake_push.estimation.filters import Belief
from drake_push.planning.straight_push import (  # noqa: F401 (the demos' names for them)
    STRAIGHT_APPROACH_S,
    STRAIGHT_HOLD_S,
    straight_push_motion,
)
from drake_push.plant.trajectory import preshape_selector
from drake_push.station import Station
from drake_push.systems import ObjectPositionsOverride
from drake_push.systems.held_objects import NOTHING
from drake_push.systems.planner_io import ObjectEstimates
from drake_push.systems.rearrangement_source import EVERY, RearrangedObjects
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


def scenario_estimates(world: WorldModel, seed: int = 0) -> ObjectEstimates:
    """What a planner system knows before it senses anything: each object's pose samples from
    its scenario uncertainty (:func:`~drake_push.core.uncertainty.object_samples`, the nominal
    pose first; one particle where the pose is known), equally weighted."""
    rng = np.random.default_rng(seed)
    beliefs = {}
    for name, obj in world.objects.items():
        particles = object_samples(obj, rng)
        beliefs[name] = Belief(particles, np.full(len(particles), 1.0 / len(particles)))
    return ObjectEstimates(beliefs)


def feed_estimates(builder: DiagramBuilder, system, estimates: ObjectEstimates,
                   name: str = "object_estimates"):
    """A source of fixed :class:`ObjectEstimates` (an open-loop planner system's input) wired into
    ``system``'s ``object_estimates`` input; returns the source."""
    source = builder.AddNamedSystem(name, ConstantValueSource(AbstractValue.Make(estimates)))
    builder.Connect(source.get_output_port(), system.GetInputPort("object_estimates"))
    return source


def known_poses(world: WorldModel) -> ObjectEstimates:
    """Every object at its scenario pose, known exactly."""
    return ObjectEstimates.exact({name: obj.pose for name, obj in world.objects.items()})


def first_plan(simulator: Simulator, system, where: str, what: str):
    """Initialises ``simulator`` (a planner system plans in its initialisation event) and returns
    the system's execution; an InputError "``where``: no ``what``: <reason>" when it found none."""
    simulator.Initialize()
    ex = system.execution(system.GetMyContextFromRoot(simulator.get_context()))
    if not ex.status.ok:
        raise InputError(f"{where}: no {what}: {ex.status.reason}")
    return ex


def pushed_objects(builder: DiagramBuilder, station: Station, robot_positions: OutputPort,
                   pushed: str | None = None) -> RearrangedObjects:
    """Kinematic mode: ``pushed`` (None: every object the hand meets) moves as the quasi-static
    model predicts from the hand's motion (``robot_positions``: arm then hand, as the station takes
    them), the hand's footprint from its current preshape; the others stay. Wired into the
    station's object poses."""
    plant, robot = station.plant, station.robot
    objects = builder.AddNamedSystem("pushed_objects", RearrangedObjects(
        plant, robot, station.world, station.object_names,
        period=min(station.world.scenario.simulation.publish_period, 0.01)))
    builder.Connect(robot_positions, objects.GetInputPort("robot_positions"))
    n_arm, n = plant.num_positions(robot.arm), robot_positions.size()
    preshape = builder.AddNamedSystem("pushed_objects_preshape",
                                      MatrixGain(preshape_selector(plant, robot, n_arm, n)))
    builder.Connect(robot_positions, preshape.get_input_port())
    builder.Connect(preshape.get_output_port(), objects.GetInputPort("preshape"))
    which = {"held": NOTHING, "pushed": EVERY if pushed is None else station.object_names.index(pushed)}
    for port, index in which.items():
        source = builder.AddNamedSystem(f"pushed_objects_{port}", ConstantVectorSource([float(index)]))
        builder.Connect(source.get_output_port(), objects.GetInputPort(port))
    builder.Connect(objects.GetOutputPort("object_poses"), station.object_poses_input)
    route_object_positions(builder, station, objects.GetOutputPort("object_positions"))
    return objects
