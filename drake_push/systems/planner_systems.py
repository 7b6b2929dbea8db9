"""Planners as Drake systems that plan inside the diagram (thesis ch. 6.1): the straight push,
the push-grasp (optionally with contact feedback) and the clutter-grasp.

Each reads the current object estimates (:class:`~drake_push.systems.planner_io.ObjectEstimates`,
e.g. the :class:`~drake_push.systems.estimator.ContactPoseEstimator`'s ``object_estimates``) and the
arm's measured joint positions; plans at initialisation; keeps the plan (a timed joint
trajectory of the whole robot and what its checks need) in its abstract state; and every
``check_period`` s looks at the estimates: a new estimate (a new stamp) that breaks the plan's
precondition makes it plan again from the measured arm. A planner that finds no plan (or meets
an error) reports ``ok=False`` with the reason on ``plan_status`` and holds the arm where it was
measured: it never raises inside a simulation. The decisions are pure functions of
:mod:`drake_push.planning.feedback`; these classes only adapt them to ports and events.

Commands come out in both of the station's forms: ``robot_positions`` (the kinematic station's
input: arm then hand positions, plant order) and ``arm_desired_state`` / ``hand_desired_state``
(the physics station's PD inputs: positions then velocities). :func:`drake_push.station.connect_planner`
wires them (and the measured positions) for either mode.
"""

from __future__ import annotations

import dataclasses as dc
import math
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.trajectories import PiecewisePolynomial

from drake_push.capture.region import PUSH_MARGIN
from drake_push.core.robot_facts import PUSH_PRESHAPE, WAM_HOME, Preshape
from drake_push.core.world import WorldModel
from drake_push.estimation.filters import Belief, systematic_resample
from drake_push.planning import feedback
from drake_push.planning.clutter_grasp import ARM_APPROACH, ClutterScene
from drake_push.planning.clutter_grasp import plan as plan_clutter_grasp
from drake_push.planning.feedback import FeedbackPush, moved_beyond
from drake_push.planning.grasp_motion import (
    APPROACH_S,
    CLOSE_S,
    DESCEND_S,
    HOLD_S,
    PUSH_SPEED,
    GraspMotion,
    back_off_motion,
    close_now,
    closed_preshape,
    joined,
    push_grasp_motion,
)
from drake_push.planning.grasp_scene import make_scene
from drake_push.planning.push_grasp import GraspPlanner, plan_push_grasp, plan_relaxed
from drake_push.planning.push_task import PushTask
from drake_push.planning.straight_push import plan_straight_push, straight_push_motion
from drake_push.plant.motion import Motion, approach_from_above, plan_motion
from drake_push.plant.robot import WamBh280
from drake_push.plant.trajectory import desired_state_selector, robot_trajectory
from drake_push.systems.planner_io import ObjectEstimates, PlanStatus

#: The belief's weight that counts as "every particle captured": the MPF keeps a few stray
#: particles (its process noise), which would otherwise hold every push to its planned end.
STOP_FRACTION = 0.95

#: m a particle may overlap the measured hand and count as touching it, beyond the hand's motion
#: over one check (the estimate it reads is an update old): the sensors read contact within 2 mm.
CONTACT_SLACK = 0.003

#: m a particle's needed push may exceed the remaining push and count as captured by it: the
#: capture regions' PUSH_MARGIN, the safety push their distances add beyond what the quasi-static
#: model needs. Without it, a plan made for a few samples (one, the mean, at sigma1) of a belief
#: whose particles spread a millimetre captures about half of them, and the push is abandoned
#: (backed off and replanned) for particles the model says it captures.
CAPTURE_TOLERANCE = PUSH_MARGIN

#: How far (m, rad) an estimate may move from the pose a plan was made for before the push starts.
TOL_XY, TOL_THETA = 0.01, 0.1


@dc.dataclass(frozen=True)
class Execution:
    """A planner system's abstract state: never mutated, replaced at each change (so copying
    a context shares it). ``trajectory``: the robot positions ``[arm, hand]`` over absolute time
    (None before the first plan); ``t_push``: when its push starts (s); ``planned``: the
    object poses X_WO the plan assumed; ``pushed``: push distance (m) executed by earlier pushes
    (those cut short or backed off); ``push``/``grasp``: a push-grasp's feedback state and motion;
    ``may_replan``: whether the feedback may abandon the push for a new plan; ``replan_failed``: a
    replan found no plan (the execution goes on with its plan, and replans no more); ``result``:
    what the planner returned (its plan, e.g. a :class:`~drake_push.planning.grasp_plan.GraspPlan`),
    for those who draw or report it."""

    trajectory: PiecewisePolynomial | None = None
    status: PlanStatus = dc.field(default_factory=PlanStatus)
    stamp: int = -1
    t_push: float = math.inf
    t_push_end: float = math.inf
    preshape: Preshape = PUSH_PRESHAPE
    planned: dict = dc.field(default_factory=dict)
    pushed: float = 0.0
    push: FeedbackPush | None = None
    grasp: GraspMotion | None = None
    closed: Preshape | None = None
    may_replan: bool = True
    replan_failed: bool = False
    result: object | None = None

    def __deepcopy__(self, memo) -> Execution:
        return self  # immutable by convention: a context clone shares it

    @property
    def t_end(self) -> float:
        return self.trajectory.end_time() if self.trajectory is not None else 0.0


class PlannerSystem(LeafSystem):
    """The ports, state and events every planner system shares; subclasses plan (:meth:`plan`)
    and check a running plan (:meth:`check`).

    .. pydrake_system::

        name: PlannerSystem
        input_ports:
        - object_estimates
        - measured_arm_positions
        output_ports:
        - robot_positions
        - arm_desired_state
        - hand_desired_state
        - plan_status

    Input ``object_estimates``: :class:`ObjectEstimates` (planar X_WO particles: m, m, rad).
    Input ``measured_arm_positions``: the arm's 7 joint positions (rad). Output
    ``robot_positions``: arm then hand joint positions (rad, plant order). Outputs
    ``arm_desired_state`` / ``hand_desired_state``: the actuated joints' positions (rad) then
    velocities (rad/s), in the physics station's actuator order. Output ``plan_status``:
    :class:`PlanStatus`. The commands depend on time and state only (no direct feedthrough), so
    the measured positions may come from the system's own command. Before its first plan it
    commands ``q_start`` (default WAM_HOME) with the pushing preshape.
    """

    def __init__(self, plant: MultibodyPlant, robot: WamBh280, check_period: float = 0.04,
                 q_start: np.ndarray | None = None, max_replans: int = 3) -> None:
        super().__init__()
        self._max_replans = int(max_replans)
        self._plant, self._robot = plant, robot
        self._n_arm = plant.num_positions(robot.arm)
        n = self._n_arm + plant.num_positions(robot.hand)
        self._selectors = (desired_state_selector(plant, robot.arm, 0, n),
                           desired_state_selector(plant, robot.hand, self._n_arm, n))
        q0 = np.asarray(WAM_HOME if q_start is None else q_start, dtype=float)
        start = robot_trajectory(plant, robot, [0.0], q0[None], [PUSH_PRESHAPE])
        self._before = np.concatenate([start.value(0.0).ravel(), np.zeros(n)])  # before the first plan
        self._estimates = self.DeclareAbstractInputPort("object_estimates",
                                                        AbstractValue.Make(ObjectEstimates()))
        self._measured = self.DeclareVectorInputPort("measured_arm_positions", self._n_arm)
        self._state = self.DeclareAbstractState(AbstractValue.Make(Execution()))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialise)
        self.DeclarePeriodicUnrestrictedUpdateEvent(check_period, 0.0, self._periodic)
        deps = {self.time_ticket(), self.abstract_state_ticket(self._state)}
        self.DeclareVectorOutputPort("robot_positions", BasicVector(n), self._calc_positions, deps)
        for name, S in zip(("arm_desired_state", "hand_desired_state"), self._selectors, strict=True):
            self.DeclareVectorOutputPort(name, BasicVector(S.shape[0]), self._desired_state(S), deps)
        self.DeclareAbstractOutputPort("plan_status", lambda: AbstractValue.Make(PlanStatus()),
                                       self._calc_status, {self.abstract_state_ticket(self._state)})

    # --- what subclasses give ---------------------------------------------------------------------
    def plan(self, estimates: ObjectEstimates, q_arm: np.ndarray, t: float) -> Execution:
        """A new execution from ``q_arm`` (rad) at ``t`` s, or a hold with the reason."""
        raise NotImplementedError

    def check(self, context: Context, ex: Execution, estimates: ObjectEstimates, t: float
              ) -> Execution | None:
        """The default check: before the push starts, a new estimate farther than TOL_XY / TOL_THETA
        from what the plan assumed makes it replan (at most ``max_replans`` times). None: nothing
        changes."""
        if t < ex.t_push and estimates.stamp != ex.stamp and ex.status.replans < self._max_replans and any(
                name in estimates.beliefs and moved_beyond(X, estimates.mean(name), TOL_XY, TOL_THETA)
                for name, X in ex.planned.items()):
            return self.replan(ex, estimates, self._measured.Eval(context), t)
        return None

    # --- shared machinery -------------------------------------------------------------------------
    def execution(self, context: Context) -> Execution:
        """The current execution (the abstract state)."""
        return context.get_abstract_state(self._state).get_value()

    def hold(self, q_arm: np.ndarray, preshape: Preshape, t: float, status: PlanStatus, stamp: int = -1,
             **fields) -> Execution:
        """Hold the arm at ``q_arm`` with the hand at ``preshape``: what a failed plan does."""
        q = np.repeat(np.asarray(q_arm, dtype=float)[None], 2, axis=0)  # still, over a short hold
        traj = robot_trajectory(self._plant, self._robot, [t, t + HOLD_S], q, [preshape] * 2)
        return Execution(traj, dc.replace(status, action="hold", ok=False, finished=True), stamp,
                         preshape=preshape, **fields)

    def timed_plan(self, estimates: ObjectEstimates, q_arm: np.ndarray, t: float, previous: PlanStatus,
                   plan=None) -> Execution:
        """:meth:`plan` (or ``plan``, a callable with its arguments), timed, its failures
        (exceptions included) turned into a hold."""
        start = time.perf_counter()
        try:
            ex = (self.plan if plan is None else plan)(estimates, q_arm, t)
        except Exception as err:  # a planner must not raise inside a simulation
            ex = self.hold(q_arm, PUSH_PRESHAPE, t, PlanStatus(ok=False, reason=f"planner error: {err}"),
                           estimates.stamp)
        first = previous.action == "" and not previous.plan_s
        status = dc.replace(ex.status, replans=previous.replans + (0 if first else 1),
                            plan_s=(*previous.plan_s, time.perf_counter() - start))
        return dc.replace(ex, status=status, stamp=estimates.stamp)

    def replan(self, ex: Execution, estimates: ObjectEstimates, q_arm: np.ndarray, t: float, plan=None
               ) -> Execution:
        new = self.timed_plan(estimates, np.asarray(q_arm, dtype=float), t, ex.status, plan)
        return dc.replace(new, pushed=ex.pushed + new.pushed)

    def _set(self, state, ex: Execution) -> None:
        state.get_mutable_abstract_state(self._state).set_value(ex)

    def _initialise(self, context: Context, state) -> None:
        q = np.asarray(self._measured.Eval(context), dtype=float)
        self._set(state, self.timed_plan(self._estimates.Eval(context), q, context.get_time(), PlanStatus()))

    def _periodic(self, context: Context, state) -> None:
        ex = self.execution(context)
        if ex.trajectory is None or ex.status.finished:
            return
        t = context.get_time()
        estimates = self._estimates.Eval(context)
        try:
            new = self.check(context, ex, estimates, t)
        except Exception as err:  # hold, never raise
            q = np.asarray(self._measured.Eval(context), dtype=float)
            new = self.hold(q, ex.preshape, t, dc.replace(ex.status, reason=f"planner error: {err}"),
                            ex.stamp, pushed=ex.pushed)
        ex = new or ex
        if ex.status.ok and not ex.status.finished and t >= ex.t_end:
            ex = dc.replace(ex, status=dc.replace(ex.status, action="done", finished=True))
        elif ex.status.ok and not ex.status.finished:
            ex = dc.replace(ex, status=dc.replace(ex.status, action=self._action(ex, t)))
        if new is not None or ex.status != self.execution(context).status:
            self._set(state, ex)

    @staticmethod
    def _action(ex: Execution, t: float) -> str:
        if t < ex.t_push:
            return "approach"
        return "push" if t < ex.t_push_end else "close"

    def _state_vector(self, context: Context) -> np.ndarray:
        """[q; qdot] of the robot's positions at the context's time."""
        traj = self.execution(context).trajectory
        n = self._selectors[0].shape[1] // 2
        if traj is None:
            return self._before
        t = context.get_time()
        tt = min(max(t, traj.start_time()), traj.end_time())
        q = traj.value(tt).ravel()
        inside = traj.start_time() <= t < traj.end_time() and traj.get_number_of_segments() > 0
        v = traj.EvalDerivative(tt, 1).ravel() if inside else np.zeros(n)
        return np.concatenate([q, v])

    def _desired_state(self, S: np.ndarray):
        return lambda context, output: output.SetFromVector(S @ self._state_vector(context))

    def _calc_positions(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._state_vector(context)[: output.size()])

    def _calc_status(self, context: Context, output) -> None:
        output.set_value(self.execution(context).status)

    def _motion_trajectory(self, motion: Motion) -> PiecewisePolynomial:
        return motion.trajectory(self._plant, self._robot)


def _world_with(world: WorldModel, estimates: ObjectEstimates) -> WorldModel:
    """``world`` with every estimated object at its estimate's mean pose."""
    objects = {name: dc.replace(obj, pose=estimates.mean(name)) if name in estimates.beliefs else obj
               for name, obj in world.objects.items()}
    return dc.replace(world, objects=objects)


# --- straight push ----------------------------------------------------------------------------------

class StraightPushPlannerSystem(PlannerSystem):
    """The straight push of ``task`` toward the estimated target (:func:`plan_straight_push`),
    replanned from the measured arm while the estimate moves before the push starts.

    .. pydrake_system::

        name: StraightPushPlannerSystem
        input_ports:
        - object_estimates
        - measured_arm_positions
        output_ports:
        - robot_positions
        - arm_desired_state
        - hand_desired_state
        - plan_status

    Ports as :class:`PlannerSystem`; the target's estimate is ``task.target``'s.
    """

    def __init__(self, world: WorldModel, task: PushTask, plant: MultibodyPlant, robot: WamBh280,
                 check_period: float = 0.1) -> None:
        super().__init__(plant, robot, check_period)
        self._world, self._task = world, task

    def plan(self, estimates: ObjectEstimates, q_arm: np.ndarray, t: float) -> Execution:
        world = _world_with(self._world, estimates)
        plan = plan_straight_push(world, self._task, q_home=q_arm)
        if not plan.success:
            return self.hold(q_arm, plan.preshape, t, PlanStatus(ok=False, reason=plan.reason))
        motion = straight_push_motion(plan)
        motion.times = [t + x for x in motion.times]
        t_push = motion.times[motion.labels.index("push") - 1] if "push" in motion.labels else t
        return Execution(self._motion_trajectory(motion), PlanStatus(action="approach"), t_push=t_push,
                         t_push_end=t_push + float(plan.times[-1]), preshape=plan.preshape,
                         planned={self._task.target: world.object(self._task.target).pose.copy()},
                         result=plan)


# --- push-grasp ------------------------------------------------------------------------------------

def planning_samples(belief: Belief, n: int, rng: np.random.Generator) -> np.ndarray:
    """(<= n, 3) goal samples for a grasp planner from a belief: its weighted mean first (the
    planners' nominal sample), then a systematic resample of its particles."""
    k = len(belief.weights)
    if k == 1:
        return belief.particles.copy()
    if n <= 1:
        return belief.mean()[None]
    idx = systematic_resample(belief.weights, min(n, k) - 1, rng)
    return np.vstack([belief.mean()[None], belief.particles[idx]])


class PushGraspPlannerSystem(PlannerSystem):
    """A push-grasp of ``planner.target`` planned from its estimate (thesis Algorithm 1 over up
    to ``n_samples`` samples of the belief), optionally finished by contact feedback (ch. 6.1).

    .. pydrake_system::

        name: PushGraspPlannerSystem
        input_ports:
        - object_estimates
        - measured_arm_positions
        output_ports:
        - robot_positions
        - arm_desired_state
        - hand_desired_state
        - plan_status
        - push_line

    Ports as :class:`PlannerSystem`, and ``push_line``: during a push, the palm centre's place on
    the push line and the push's current end (x, y, x, y in W, m; nan otherwise), what
    :class:`RemainingPushVisualizer` draws. The plan's capture region must hold ``capture_fraction``
    of the samples (1: the conservative planner); with ``relax``, the largest fraction down to it
    that finds a plan (:func:`~drake_push.planning.push_grasp.plan_relaxed`). With ``feedback``,
    every ``check_period`` s during the push a new estimate is tested against the plan's capture region
    (:class:`~drake_push.planning.feedback.FeedbackPush`, at the measured hand's place on the
    line): the push stops, closes and holds as soon as every particle is captured (``stop_fraction``
    of the weight), and, for a plan made for a fraction P < 1 of the samples, backs off along
    its own path and replans (at most ``max_replans`` times) when less than ``replan_fraction``
    of the belief is still capturable (or, at the push's planned end, when not every particle is
    captured); where that replan finds no plan, the push goes on to its planned end and closes
    if it still captures some of the belief (else it backs off and holds, with the reason). A
    plan that captures every sample is never abandoned (its own push is the open-loop promise;
    feedback only stops it early). Without it the plan
    runs to its end (open loop). Before the push (either way), a new estimate of which the
    planned push captures less than ``replan_fraction`` makes it replan from the measured arm:
    the plan's precondition. A plan's replan fraction is at most the fraction that found it (a
    plan for P of the samples would otherwise fail its own precondition). With ``predict`` each
    plan (the execution's ``result``) also holds its samples' predicted motion
    (``predicted_motion``), for drawing.
    """

    def __init__(self, planner: GraspPlanner, plant: MultibodyPlant, robot: WamBh280, *,
                 capture_fraction: float = 1.0, feedback: bool = False, replan_fraction: float = 0.5,
                 stop_fraction: float = STOP_FRACTION, max_replans: int = 2, n_samples: int = 50,
                 speed: float = PUSH_SPEED, check_period: float = 0.04, seed: int = 0,
                 relax: bool = True, predict: bool = False) -> None:
        super().__init__(plant, robot, check_period, max_replans=max_replans)
        self._relax = bool(relax)
        self._planner = planner
        self._target = planner.target
        self._fraction = float(capture_fraction)
        self._feedback = bool(feedback)
        self._replan_fraction = float(replan_fraction)
        self._stop_fraction = float(stop_fraction)
        self._n_samples, self._speed, self._seed = int(n_samples), float(speed), int(seed)
        self._predict = bool(predict)
        obj = planner.world.object(self._target)
        self._width = 2 * float(obj.type.footprint().bounding_radius)
        self._lag = self._speed * check_period + CONTACT_SLACK
        deps = {self.time_ticket(), self.abstract_state_ticket(self._state)}
        self.DeclareVectorOutputPort("push_line", BasicVector(4), self._calc_push_line, deps)
        self._fk = plant.CreateDefaultContext()  # the measured hand, for the feedback's checks

    def measured_progress(self, ex: Execution, q_arm: np.ndarray) -> float:
        """How far (m) along the push line the measured arm has the palm centre: the sensors'
        hand, which lags the commanded one in physics; the belief's particles are relative to it."""
        self._plant.SetPositions(self._fk, self._robot.arm, np.asarray(q_arm, dtype=float))
        p_W = self._robot.hand_frame.CalcPoseInWorld(self._fk).translation()[:2]
        X0 = ex.push.X_Wh0
        return float((p_W - X0[:2]) @ np.array([math.cos(X0[2]), math.sin(X0[2])]))

    def _calc_push_line(self, context: Context, output: BasicVector) -> None:
        ex, t = self.execution(context), context.get_time()
        if ex.push is None or not ex.t_push <= t < ex.t_push_end:
            output.SetFromVector(np.full(4, np.nan))
            return
        s = self._progress(ex, t)
        end = ex.push.hand_pose(max(s, ex.push.end))
        output.SetFromVector(np.concatenate([ex.push.hand_pose(s)[:2], end[:2]]))

    @property
    def target(self) -> str:
        return self._target

    def plan(self, estimates: ObjectEstimates, q_arm: np.ndarray, t: float) -> Execution:
        preshape = self._planner.preshapes[0]
        belief = estimates.beliefs.get(self._target)
        if belief is None or not np.isfinite(belief.particles).all():
            why = (f"no estimate of {self._target}" if belief is None
                   else f"{self._target}'s estimate is not finite")
            return self.hold(q_arm, preshape, t, PlanStatus(ok=False, reason=why))
        rng = np.random.default_rng([self._seed, max(estimates.stamp, 0)])
        goal = planning_samples(belief, self._n_samples, rng)
        others = {name: b.particles for name, b in estimates.beliefs.items() if name != self._target}
        scene = make_scene(_world_with(self._planner.world, estimates), self._target, goal_samples=goal,
                           obstacle_samples=others, seed=self._seed)
        search = plan_relaxed if self._relax else plan_push_grasp
        kwargs = {"capture_fraction": self._fraction, "predict": self._predict}
        plan = search(self._planner, scene, approach_from=q_arm, **kwargs)
        if not plan.success and plan.failures.get("approach"):
            # No candidate has a collision-free approach from here (against the planning model):
            # the best plan, its approach the motion's (a descent, else the plain joint move), as the
            # planner without the check. Bench feedback, medium clutter sigma4 scene 6: no candidate's
            # approach is free, and the unchecked one succeeds in all 3 draws.
            plan = search(self._planner, scene, **kwargs)
        if not plan.success:
            return self.hold(q_arm, preshape, t, PlanStatus(ok=False, reason=plan.reason))
        closed = closed_preshape(self._width, plan.preshape)
        grasp = push_grasp_motion(plan, self._planner.models[plan.preshape], q_arm, closed, t, self._speed)
        # a plan for P of the belief must not fail its own precondition (P below the replan fraction)
        push = FeedbackPush(self._planner.regions[plan.preshape], plan.X_Wh_start, plan.push_distance,
                            self._stop_fraction, min(self._replan_fraction, plan.capture_fraction),
                            lag=self._lag, tolerance=CAPTURE_TOLERANCE)
        return Execution(self._motion_trajectory(grasp.motion), PlanStatus(action="approach"),
                         t_push=grasp.t_push, t_push_end=grasp.t_push + plan.push_distance / self._speed,
                         preshape=plan.preshape, planned={self._target: belief.mean()}, push=push,
                         grasp=grasp, closed=closed, may_replan=plan.capture_fraction < 1.0,
                         result=plan)

    def pushed(self, context: Context) -> float:
        """Push distance (m) executed so far: earlier pushes and the current one up to now."""
        ex = self.execution(context)
        return ex.pushed + self._progress(ex, context.get_time())

    def _progress(self, ex: Execution, t: float) -> float:
        if ex.push is None or t <= ex.t_push:
            return 0.0
        return min((min(t, ex.t_push_end) - ex.t_push) * self._speed, ex.push.distance)

    def check(self, context: Context, ex: Execution, estimates: ObjectEstimates, t: float
              ) -> Execution | None:
        if ex.push is None or estimates.stamp == ex.stamp:
            return None
        belief = estimates.beliefs.get(self._target)
        if belief is None:
            return None
        s = self._progress(ex, t)  # commanded
        s_hand = s if t < ex.t_push else float(np.clip(
            self.measured_progress(ex, self._measured.Eval(context)), 0.0, ex.push.distance))
        decision, push = ex.push.check(s_hand, belief.particles, belief.weights)
        replans_left = ex.status.replans < self._max_replans and not ex.replan_failed
        can_replan = decision.action == feedback.REPLAN and replans_left and ex.may_replan
        if t < ex.t_push:  # the precondition: the planned push still captures enough of the belief
            if decision.captured < ex.push.replan_fraction and replans_left:
                new = self.replan(ex, estimates, self._measured.Eval(context), t)
                if new.status.ok or decision.captured <= 0.0:
                    return new
                return self._replan_failed(ex, new)  # holding is a sure failure: the plan goes on
            return dc.replace(ex, stamp=estimates.stamp)
        if not self._feedback:
            return None
        ex = dc.replace(ex, push=push, stamp=estimates.stamp)
        q_now = ex.trajectory.value(t).ravel()[: self._n_arm]
        if decision.action == feedback.STOP and t < ex.t_push_end:
            motion = close_now(q_now, ex.preshape, ex.closed, t)
            return dc.replace(ex, trajectory=self._motion_trajectory(motion), t_push_end=t, push=None,
                              pushed=ex.pushed + s, status=dc.replace(ex.status, action="close"))
        if can_replan:
            back = back_off_motion(ex.grasp, q_now, s, ex.push.distance, ex.preshape, t)
            new = self.timed_plan(estimates, back.q_end, back.t_end, ex.status)
            if new.grasp is not None:
                new = dc.replace(new, trajectory=self._motion_trajectory(joined(back, new.grasp.motion)))
                return dc.replace(new, pushed=ex.pushed + s)
            if decision.captured <= 0.0:  # nothing the push could still capture: back off, hold there
                new = dc.replace(new, trajectory=self._motion_trajectory(
                    joined(back, Motion.start(back.q_end, ex.preshape, back.t_end).hold(HOLD_S))))
                return dc.replace(new, pushed=ex.pushed + s)
            # No plan from the new belief, but the push still captures some of it: holding is a
            # sure failure, so the push goes on to its planned end and closes, replanning no more.
            ex = self._replan_failed(ex, new)
        if t >= ex.t_push_end:  # the push is over: its own close follows, no more checks
            return dc.replace(ex, push=None, pushed=ex.pushed + s)
        return ex

    @staticmethod
    def _replan_failed(ex: Execution, failed: Execution) -> Execution:
        """``ex`` going on after its replan ``failed``: that call counted, no more replans, and the
        status says why (still ``ok``: a plan runs)."""
        return dc.replace(ex, replan_failed=True, stamp=failed.stamp, status=dc.replace(
            ex.status, replans=failed.status.replans, plan_s=failed.status.plan_s,
            reason=f"replan found no plan ({failed.status.reason}); the current push goes on"))


# --- clutter-grasp ---------------------------------------------------------------------------------

class ClutterGraspPlannerSystem(PlannerSystem):
    """A grasp through clutter (thesis ch. 3, :func:`drake_push.planning.clutter_grasp.plan`) of
    ``target`` among the estimated objects, replanned while an estimate moves before the push.

    .. pydrake_system::

        name: ClutterGraspPlannerSystem
        input_ports:
        - object_estimates
        - measured_arm_positions
        output_ports:
        - robot_positions
        - arm_desired_state
        - hand_desired_state
        - plan_status

    Ports as :class:`PlannerSystem`; every object with an estimate is planned at its mean pose
    (the others where ``world`` puts them). ``dbs``: the trajectory databases, loaded once.
    """

    def __init__(self, world: WorldModel, target: str, plant: MultibodyPlant, robot: WamBh280, *,
                 speed: float = 0.08, dbs: dict | None = None, check_period: float = 0.1) -> None:
        super().__init__(plant, robot, check_period)
        self._world, self._target, self._speed = world, target, float(speed)
        self._dbs = dict(dbs or {})

    def plan(self, estimates: ObjectEstimates, q_arm: np.ndarray, t: float) -> Execution:
        world = _world_with(self._world, estimates)
        scene = ClutterScene(world, self._target, dbs=self._dbs)
        self._dbs.update(scene.dbs)
        grasp = plan_clutter_grasp(scene, "clutter")
        if not grasp.success:
            return self.hold(q_arm, scene.preshape, t, PlanStatus(ok=False, reason=grasp.reason))
        approach = approach_from_above(scene.arm, q_arm, grasp.X_WH[0], grasp.q_arm[0], fallback=True)
        motion = plan_motion(approach, scene.preshape, APPROACH_S, DESCEND_S)
        motion.times = [t + x for x in motion.times]
        t_push = motion.t_end
        distance = ARM_APPROACH + grasp.evaluation.push_distance
        motion.joints(grasp.q_arm[1:], distance=distance, speed=self._speed, label="push")
        closed = closed_preshape(2 * float(world.object(self._target).type.footprint().bounding_radius),
                                 scene.preshape)
        motion.hold(CLOSE_S, closed, label="close").hold(HOLD_S, label="hold")
        planned = {n: world.objects[n].pose.copy() for n in scene.names if world.objects[n].movable}
        return Execution(self._motion_trajectory(motion), PlanStatus(action="approach"), t_push=t_push,
                         t_push_end=t_push + distance / self._speed, preshape=scene.preshape, planned=planned,
                         result=grasp)


#: The remaining push's colour in replays.
REMAINING_PUSH_RGBA = (0.9, 0.15, 0.1, 0.85)


class RemainingPushVisualizer(LeafSystem):
    """Draws the push still to go (from the palm centre to the push's current end) as a red bar
    on the support in Meshcat, recorded into replays, so a replay shows the end moving in as the
    belief shrinks (thesis Fig. 6.1's d').

    .. pydrake_system::

        name: RemainingPushVisualizer
        input_ports:
        - push_line

    Input ``push_line``: x, y of the palm centre and of the push's end in W (m); nan: no push (the
    bar is hidden). ``z``: the support's height (m); publishes every ``period`` s.
    """

    def __init__(self, meshcat, z: float, period: float, path: str = "/remaining_push") -> None:
        super().__init__()
        self._meshcat, self._z, self._path = meshcat, float(z), path
        meshcat.SetObject(path, Box(1.0, 0.012, 0.004), Rgba(*REMAINING_PUSH_RGBA))
        meshcat.SetProperty(path, "visible", False)
        self._line = self.DeclareVectorInputPort("push_line", 4)
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)

    def _publish(self, context: Context) -> None:
        t = context.get_time()
        p = np.asarray(self._line.Eval(context), dtype=float)
        length = float(np.hypot(*(p[2:] - p[:2]))) if np.isfinite(p).all() else 0.0
        self._meshcat.SetProperty(self._path, "visible", length > 1e-4, t)
        if length > 1e-4:
            mid, yaw = 0.5 * (p[:2] + p[2:]), math.atan2(p[3] - p[1], p[2] - p[0])
            self._meshcat.SetTransform(self._path, RigidTransform(RotationMatrix.MakeZRotation(yaw),
                                                                  [*mid, self._z + 0.003]), t)
            self._meshcat.SetProperty(self._path, "scale", [length, 1.0, 1.0], t)
