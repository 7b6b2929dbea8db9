"""A push-grasp executed in Drake's contact simulation, open loop or with contact feedback
(thesis ch. 6.1): the closed-loop diagram and one trial of it.

The diagram: the physics station with the target as a free body at its *true* pose; the hand's
:class:`~drake_push.systems.contact_sensors.ContactSensors`; a manifold particle filter
(:class:`~drake_push.systems.estimator.ContactPoseEstimator`) started from the prior belief; and a
:class:`~drake_push.systems.planner_systems.PushGraspPlannerSystem` reading the filter's
``object_estimates``, all connected by port name. Open loop, the planner reads the prior belief
from a constant source (no sensors, no filter) and runs its conservative plan to the end.

A trial succeeds when, at the end (the hand closed and held), the target stands upright and its
centre of mass lies between the closed fingers: inside the convex hull, in front of the palm, of
the hand's footprint at its closed preshape (:class:`~drake_push.capture.grasp.GraspZone` with no
margin; the capture regions' margin is for the open hand at the end of the push).

The filter's contact manifold is built for one preshape, so a feedback planner keeps the
preshape of its first plan: its replans change the direction and the offset, not the aperture.
"""

from __future__ import annotations

import dataclasses as dc
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource

from drake_push.capture.grasp import GraspZone
from drake_push.core import se2
from drake_push.core.robot_facts import WAM_HOME
from drake_push.core.world import WorldModel
from drake_push.estimation.filters import Belief
from drake_push.estimation.observation import SensorNoise
from drake_push.estimation.trial import EstimationConfig, build_models
from drake_push.planning.grasp_motion import APPROACH_S, DESCEND_S
from drake_push.planning.grasp_scene import make_scene
from drake_push.planning.push_grasp import GraspPlanner, plan_relaxed
from drake_push.plant.hand import hand_footprint
from drake_push.station import Station, add_station, connect_planner
from drake_push.systems.contact_sensors import ContactSensors
from drake_push.systems.estimator import ContactPoseEstimator
from drake_push.systems.planar_pose import FramePlanarPose
from drake_push.systems.planner_io import ObjectEstimates, PlanStatus
from drake_push.systems.planner_systems import PushGraspPlannerSystem, planning_samples

#: Filter set-up (as the MPF demo's): sensor patches per link, read rate (Hz), particles.
PATCHES, RATE_HZ, PARTICLES = 4, 25.0, 150

#: Capture fraction of the feedback planner's first plan, and the fraction below which it replans.
CAPTURE_FRACTION, REPLAN_FRACTION = 0.7, 0.5

#: The simulated sensors' error rates. The filter's model assumes 1% per patch and reading, but
#: with some 30 patches a 1% false-positive rate reads "contact" somewhere a quarter of the time,
#: and each such reading puts the MPF's belief on the contact manifold: the simulated sensors are
#: exact here (the filter still allows for errors).
SENSOR_NOISE = SensorNoise(0.0, 0.0)

#: Simulated seconds a trial may run at most beyond its plan (replans included).
MAX_SIM_S = 30.0


@dc.dataclass
class FeedbackTrial:
    """What one execution did: grasped at the end; the status's reason when not planned; push
    distance executed (m, every push, backed-off ones included); simulated seconds to the end of
    the grasp; planning seconds of each call (first plan first); replans; wall seconds."""

    mode: str
    planned: bool
    grasped: bool
    reason: str
    push_distance: float
    execution_s: float
    plan_s: tuple[float, ...]
    replans: int
    wall_s: float
    final_pose: list[float] = dc.field(default_factory=list)


@dc.dataclass
class ClosedLoop:
    """Handles into a built closed-loop diagram."""

    diagram: object
    station: Station
    planner: PushGraspPlannerSystem
    estimator: ContactPoseEstimator | None
    truth: FramePlanarPose
    sensors: ContactSensors | None


def estimation_config(world: WorldModel, target: str, preshape) -> EstimationConfig:
    """The filter's models for ``target`` pushed at ``preshape`` (the MPF demo's settings)."""
    otype = world.object(target).type
    return EstimationConfig(object_type=otype.name, spread=preshape.spread, proximal=preshape.proximal,
                            palm_height=0.06, patches=PATCHES, contact_distance=0.002, n_theta=90,
                            spacing=0.0015, calibration=otype.calibration)


def prior_belief(mean: np.ndarray, sigma_xy: float, sigma_theta: float, n: int, rng: np.random.Generator
                 ) -> Belief:
    """n Gaussian particles around ``mean`` (a little spread even for a known pose: the filter needs it)."""
    sigma = np.array([max(sigma_xy, 1e-3)] * 2 + [max(sigma_theta, 1e-2)])
    X = np.asarray(mean, dtype=float) + rng.normal(size=(n, 3)) * sigma
    X[:, 2] = se2.wrap(X[:, 2])
    return Belief(X, np.full(n, 1.0 / n))


def build_closed_loop(world: WorldModel, target: str, planner: GraspPlanner, prior: Belief,
                      X_WO_true: np.ndarray, *, feedback: bool, capture_fraction: float = 1.0,
                      replan_fraction: float = REPLAN_FRACTION, meshcat=None, seed: int = 0,
                      rate_hz: float = RATE_HZ, sensor_noise: SensorNoise = SENSOR_NOISE,
                      plan_seed: int = 0, n_samples: int = 50,
                      builder: DiagramBuilder | None = None, build: bool = True) -> ClosedLoop:
    """The diagram of one execution (see the module docstring); ``planner`` must have one
    preshape when ``feedback`` (the filter's). ``plan_seed`` and ``n_samples``: the planner
    system's (as :func:`first_plan`'s, so that it makes that plan); ``seed``: the sensors' and
    the filter's. ``build=False``: the systems are added to
    ``builder`` and ``diagram`` is left None, for the caller to add more (visualisers) and build."""
    objects = dict(world.objects)
    objects[target] = dc.replace(objects[target], pose=np.asarray(X_WO_true, dtype=float))
    true_world = dc.replace(world, objects=objects)
    builder = builder or DiagramBuilder()
    station = add_station(builder, true_world, meshcat, mode="physics")
    system = builder.AddNamedSystem("planner", PushGraspPlannerSystem(
        planner, station.plant, station.robot, capture_fraction=capture_fraction, feedback=feedback,
        replan_fraction=replan_fraction, seed=plan_seed, n_samples=n_samples))
    connect_planner(builder, station, system)
    estimator = sensors = None
    if feedback:
        models = build_models(estimation_config(world, target, planner.preshapes[0]))
        sensors = builder.AddNamedSystem("contact_sensors", ContactSensors(
            station.plant, models.layout, {target: models.outline}, rate_hz, 0.002, sensor_noise, seed))
        builder.Connect(station.query_object_output, sensors.GetInputPort("query_object"))
        mpf = models.filter("mpf", len(prior.weights))
        estimator = builder.AddNamedSystem("estimator", ContactPoseEstimator(
            mpf, prior, rate_hz, seed, start_time=APPROACH_S + DESCEND_S - 0.2, object_name=target))
        builder.Connect(sensors.GetOutputPort("hand_pose"), estimator.GetInputPort("hand_pose"))
        builder.Connect(sensors.GetOutputPort("contacts"), estimator.GetInputPort("contacts"))
        builder.Connect(estimator.GetOutputPort("object_estimates"), system.GetInputPort("object_estimates"))
    else:
        source = builder.AddNamedSystem("prior", ConstantValueSource(
            AbstractValue.Make(ObjectEstimates({target: prior}))))
        builder.Connect(source.get_output_port(), system.GetInputPort("object_estimates"))
    body = station.plant.GetBodyByName(target)
    frame = station.plant.GetBodyFrameIdOrThrow(body.index())
    truth = builder.AddNamedSystem("true_pose", FramePlanarPose(frame))
    builder.Connect(station.query_object_output, truth.GetInputPort("query_object"))
    return ClosedLoop(builder.Build() if build else None, station, system, estimator, truth, sensors)


def grasped(loop: ClosedLoop, context, target: str) -> bool:
    """The grasp criterion on the simulated target and hand (see the module docstring)."""
    plant, station = loop.station.plant, loop.station
    plant_context = plant.GetMyContextFromRoot(context)
    X_WO3 = plant.GetBodyByName(target).EvalPoseInWorld(plant_context)
    if X_WO3.rotation().matrix()[2, 2] < 0.9:  # fell over
        return False
    X_WH = station.robot.hand_frame.CalcPoseInWorld(plant_context)
    zH = X_WH.rotation().matrix()[:, 2]
    X_Wh = np.array([*X_WH.translation()[:2], np.arctan2(zH[1], zH[0])])
    X_WO = se2.from_transform(X_WO3)
    otype = station.world.object(target).type
    ex = loop.planner.execution(loop.planner.GetMyContextFromRoot(context))
    z_palm = X_WH.translation()[2] - station.world.object(target).z
    closed = hand_footprint(ex.closed or ex.preshape, (-z_palm, otype.height - z_palm)).polygons
    zone = GraspZone.from_hand(closed, margin=0.0)  # between the closed fingers, in front of the palm
    return bool(zone.grasped(se2.relative(X_Wh, X_WO), otype.center_of_mass[:2]))


def run_closed_loop(loop: ClosedLoop, target: str, max_s: float = MAX_SIM_S, step: float = 0.25
                    ) -> tuple[Simulator, PlanStatus, bool]:
    """Simulate from the arm at WAM_HOME until the planner finishes its motion (or ``max_s``);
    the simulator, the final status and whether the first plan succeeded."""
    simulator = Simulator(loop.diagram)
    context = simulator.get_mutable_context()
    plant = loop.station.plant
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), loop.station.robot.arm, WAM_HOME)
    simulator.Initialize()
    planner_context = loop.planner.GetMyContextFromRoot(context)
    first_ok = loop.planner.execution(planner_context).status.ok
    t = 0.0
    while t < max_s:
        ex = loop.planner.execution(planner_context)
        if ex.status.finished and t >= ex.t_end:
            break
        t = min(max_s, t + step)
        simulator.AdvanceTo(t)
    return simulator, loop.planner.execution(planner_context).status, first_ok


def run_trial(world: WorldModel, target: str, planner: GraspPlanner, prior: Belief,
              X_WO_true: np.ndarray, *, feedback: bool, capture_fraction: float = 1.0, seed: int = 0,
              plan_seed: int = 0, n_samples: int = 50, meshcat=None) -> FeedbackTrial:
    """One execution in Drake's physics (see the module docstring)."""
    start = time.perf_counter()
    loop = build_closed_loop(world, target, planner, prior, X_WO_true, feedback=feedback,
                             capture_fraction=capture_fraction, seed=seed, meshcat=meshcat,
                             plan_seed=plan_seed, n_samples=n_samples)
    simulator, status, first_ok = run_closed_loop(loop, target)
    context = simulator.get_context()
    pushed = loop.planner.pushed(loop.planner.GetMyContextFromRoot(context))
    final = loop.truth.GetOutputPort("X_WF").Eval(loop.truth.GetMyContextFromRoot(context))
    mode = "feedback" if feedback else "open_loop"
    return FeedbackTrial(mode, first_ok, status.ok and grasped(loop, context, target), status.reason,
                         float(pushed), float(context.get_time()), tuple(status.plan_s), int(status.replans),
                         time.perf_counter() - start, [float(v) for v in final])


def first_plan(planner: GraspPlanner, world: WorldModel, target: str, prior: Belief,
               capture_fraction: float, n_samples: int = 50, seed: int = 0):
    """The plan a planner system would make at initialisation from ``prior`` (its preshape picks
    the filter's models)."""
    rng = np.random.default_rng([seed, 0])
    scene = make_scene(world, target, goal_samples=planning_samples(prior, n_samples, rng), seed=seed)
    return plan_relaxed(planner, scene, capture_fraction=capture_fraction)
