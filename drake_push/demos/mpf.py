"""The manifold particle filter demo: a diagram in which the WAM pushes a box, the hand's
contact sensors read the scene, and the estimator tracks the box; a Meshcat replay
draws the particle cloud next to the true box.

Kinematic mode: the box moves by the QuasiStaticPusher system along the
planned hand path (uniform pressure, mid-range mu_c; the filter knows only
the ranges). Physics mode: the box is a free body of the MultibodyPlant and moves
by Drake's contact simulation. Either way the sensors read the geometry
through the SceneGraph's QueryObject.
"""

from __future__ import annotations

import dataclasses as dc
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from drake_push.core import se2
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME
from drake_push.core.world import WorldModel
from drake_push.demos import scenario_name
from drake_push.demos.common import (
    STRAIGHT_APPROACH_S,
    STRAIGHT_HOLD_S,
    run_recorded,
    start_arm,
    straight_push_motion,
)
from drake_push.estimation.filters import Belief
from drake_push.estimation.trial import EstimationConfig, build_models
from drake_push.planning.straight_push import plan_straight_push
from drake_push.station import add_station, connect_robot_trajectory
from drake_push.systems.contact_sensors import ContactSensors
from drake_push.systems.estimator import (
    ESTIMATE_RGBA,
    PARTICLE_RGBA,
    ContactPoseEstimator,
    ParticleCloudVisualizer,
)
from drake_push.systems.planar_pose import FramePlanarPose
from drake_push.systems.quasi_static_pusher import PushedObject, QuasiStaticPusher
from drake_push.viz.meshcat_replay import WORLD_FRAME, Caption, fresh_meshcat


@dc.dataclass
class MpfDemoResult:
    scenario: str
    html: str
    mode: str
    filter: str
    particles: int
    patches: int
    rate_hz: float
    updates: int
    contact_updates: int
    final_true_pose: list[float]
    final_estimate: list[float]
    final_error_mm: float
    mean_error_mm: float
    final_rmse_mm: float
    wall_s: float


def run_mpf_demo(world: WorldModel, html: str | Path, meshcat=None, filter_name: str = "mpf",
                 patches: int = 4, rate_hz: float = 25.0, n_particles: int = 300, seed: int = 0,
                 mode: str | None = None, *, source: str | Path | None = None) -> MpfDemoResult:
    """Plan the scenario's push, run the sensing-and-estimation diagram, write the replay.
    ``source``: the scenario file, for naming in the summary and errors."""
    start = time.perf_counter()
    name = scenario_name(world, source)
    push = world.scenario.task.push
    if push is None:
        raise InputError(f"{name}: task.push: the MPF demo needs a push")
    target = world.object(push.target)
    plan = plan_straight_push(world, push)
    if not plan.success:
        raise InputError(f"{name}: no feasible push: {plan.reason}")
    mode = mode or world.scenario.simulation.object_mode
    config = EstimationConfig(object_type=target.type.name, spread=plan.preshape.spread,
                              proximal=plan.preshape.proximal, palm_height=push.height,
                              patches=patches, contact_distance=0.002, n_theta=90, spacing=0.0015,
                              calibration=target.type.calibration)
    models = build_models(config)

    meshcat = fresh_meshcat(meshcat)
    builder = DiagramBuilder()
    station = add_station(builder, world, meshcat, mode=mode)
    motion = straight_push_motion(plan, STRAIGHT_APPROACH_S, STRAIGHT_HOLD_S)
    push_t, end_t = STRAIGHT_APPROACH_S + plan.times, motion.t_end
    connect_robot_trajectory(builder, station, motion.trajectory(station.plant, station.robot))
    if mode == "kinematic":
        # The true box: the QuasiStaticPusher system, driven by the planned planar hand path
        # (held at its start during the approach from above, where the hand is high).

        if station.object_names != [target.name]:
            raise InputError(f"{name}: the MPF demo pushes one movable object, found {station.object_names}")
        hand_t = np.concatenate([[0.0], push_t, [end_t]])
        hand_path = np.vstack([plan.X_Wh[:1], plan.X_Wh, plan.X_Wh[-1:]])
        hand_source = builder.AddNamedSystem("hand_path", TrajectorySource(
            PiecewisePolynomial.FirstOrderHold(hand_t, hand_path.T)))
        mu = float(np.mean(models.motion.mu_range))  # the filter knows only the range
        pusher = builder.AddNamedSystem("quasi_static_pusher", QuasiStaticPusher(
            [PushedObject.of_type(target.name, target.type, tuple(target.pose), mu, z=target.z,
                                  footprint=models.motion.footprint)], pusher=models.motion.pusher))
        builder.Connect(hand_source.get_output_port(), pusher.GetInputPort("hand_pose"))
        builder.Connect(pusher.GetOutputPort("object_poses"), station.object_poses_input)

    sensors = builder.AddNamedSystem("contact_sensors", ContactSensors(
        station.plant, models.layout, {target.name: models.outline}, rate_hz, config.contact_distance,
        config.sensor_noise, seed))
    builder.Connect(station.query_object_output, sensors.GetInputPort("query_object"))
    rng = np.random.default_rng(seed)
    sigma = np.array([max(target.sigma_xy, 1e-3)] * 2 + [max(target.sigma_theta, 1e-2)])
    prior_mean = target.pose + rng.normal(size=3) * sigma
    particle_filter = models.filter(filter_name, n_particles)
    belief: Belief = particle_filter.initial_belief(prior_mean, sigma, plan.X_Wh[0], rng)
    estimator = builder.AddNamedSystem("estimator", ContactPoseEstimator(
        particle_filter, belief, rate_hz, seed, start_time=STRAIGHT_APPROACH_S))
    builder.Connect(sensors.GetOutputPort("hand_pose"), estimator.GetInputPort("hand_pose"))
    builder.Connect(sensors.GetOutputPort("contacts"), estimator.GetInputPort("contacts"))
    cloud = builder.AddNamedSystem("particle_cloud", ParticleCloudVisualizer(
        meshcat, models.outline, n_particles, target.z, target.type.height, 1.0 / rate_hz))
    builder.Connect(estimator.GetOutputPort("particles"), cloud.GetInputPort("particles"))
    builder.Connect(estimator.GetOutputPort("mean_pose"), cloud.GetInputPort("mean_pose"))
    body = station.plant.GetBodyByName(target.name)
    frame_id = station.plant.GetBodyFrameIdOrThrow(body.index())
    truth = builder.AddNamedSystem("true_pose", FramePlanarPose(frame_id))
    builder.Connect(station.query_object_output, truth.GetInputPort("query_object"))
    logs = {}
    ports = (("truth", truth.GetOutputPort("X_WF")), ("mean", estimator.GetOutputPort("mean_pose")),
             ("contacts", sensors.GetOutputPort("contacts")))
    for key, port in ports:
        sink = builder.AddNamedSystem(f"log_{key}", VectorLogSink(port.size(), 1.0 / rate_hz))
        builder.Connect(port, sink.get_input_port())
        logs[key] = sink
    diagram = builder.Build()

    simulator = Simulator(diagram)
    start_arm(simulator, station, WAM_HOME)
    caption = Caption(
        f"{filter_name.upper()} estimating {target.name}'s pose from the hand's contact sensors",
        (f"{patches} sensor patches per hand link, read at {rate_hz:g} Hz; {n_particles} particles "
         f"({cloud.n_draw} drawn). Estimation starts when the push starts ({STRAIGHT_APPROACH_S:g} s).",),
        ((f"{target.name}: the true object", tuple(target.type.rgba)),
         ("particles of the belief (thin slabs on the table)", PARTICLE_RGBA),
         ("the estimate: the belief's mean pose (taller block)", ESTIMATE_RGBA), WORLD_FRAME))
    out = run_recorded(simulator, meshcat, end_t, html, caption)

    context = simulator.get_context()
    got = {k: s.FindLog(context) for k, s in logs.items()}
    t = got["mean"].sample_times()
    during = t > STRAIGHT_APPROACH_S + 1e-9
    err = np.hypot(*(got["mean"].data()[:2] - got["truth"].data()[:2]))[during]
    state = estimator.state(estimator.GetMyContextFromRoot(context))
    final_truth = np.array(got["truth"].data()[:, -1])
    final_est = state.belief.mean()
    final_truth[2] = float(se2.wrap(final_truth[2]))
    return MpfDemoResult(
        scenario=str(source if source is not None else name), html=str(out), mode=mode,
        filter=filter_name, particles=n_particles,
        patches=patches, rate_hz=rate_hz, updates=state.updates,
        contact_updates=int(np.sum(got["contacts"].data()[:, during].any(axis=0))),
        final_true_pose=final_truth.round(4).tolist(), final_estimate=final_est.round(4).tolist(),
        final_error_mm=round(1e3 * float(np.hypot(*(final_est[:2] - final_truth[:2]))), 2),
        mean_error_mm=round(1e3 * float(err.mean()), 2) if err.size else float("nan"),
        final_rmse_mm=round(1e3 * state.belief.rmse(final_truth), 2),
        wall_s=round(time.perf_counter() - start, 2))
