"""The rearrangement planner (thesis ch. 4, with the feedback of ch. 7 Attempt 3) as a Drake
system that plans inside the diagram.

It plans at initialisation from its inputs (the object estimates and the measured arm), keeps the
plan in its abstract state and plays it: the arm command and the hand preshape per time, and which
object is held or pushed (what :class:`~drake_push.systems.rearrangement_source.RearrangedObjects`
needs in kinematic mode). When a manipulation action that is not the goal's has finished, it reads
the estimates once and checks the rest of the plan
(:func:`~drake_push.planning.rearrangement.feedback.broken_precondition`); if it no longer holds it
replans from the estimates and the measured arm (a discrete event), the new plan starting at once.
A planning call that finds nothing, or raises, sets ``ok = False`` with the reason and holds the
arm where it was measured; nothing raises inside the simulation.
"""

from __future__ import annotations

import dataclasses as dc
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_push.core.robot_facts import OPEN_HAND, WAM_HOME, Preshape
from drake_push.core.world import WorldModel
from drake_push.planning.rearrangement.action import Goal, RearrangementPlan
from drake_push.planning.rearrangement.context import RearrangementContext
from drake_push.planning.rearrangement.feedback import (
    Observation,
    broken_precondition,
    manipulation_indices,
    observed_world,
    plan_feedback,
)
from drake_push.planning.rearrangement.planners import BUDGET_S
from drake_push.planning.rearrangement.playback import Timeline, rearrangement_motion
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.plant.robot import set_hand
from drake_push.systems.held_objects import NOTHING
from drake_push.systems.planner_io import ObjectEstimates, PlanStatus


@dc.dataclass(frozen=True)
class Played:
    """A plan being played: the plan, the world it was planned in, its motion's waypoints (times
    from ``t0``, arm configurations) and timeline; ``checked``: the last action index
    whose end was checked against the estimates."""

    plan: RearrangementPlan
    world: WorldModel
    t0: float
    times: np.ndarray
    q_arm: np.ndarray
    timeline: Timeline
    checked: int = -1


@dc.dataclass(frozen=True)
class PlannerState:
    """The system's abstract state: the plan played (None before the first plan or after a
    failure), the arm configuration held when there is none, the status, the cached context."""

    played: Played | None
    q_hold: np.ndarray
    status: PlanStatus
    ctx: RearrangementContext | None = None

    def __deepcopy__(self, memo):  # immutable: Drake's state copies may share it
        return self


def _beliefs(estimates: ObjectEstimates) -> dict[str, np.ndarray]:
    return {n: np.asarray(b.particles, dtype=float) for n, b in estimates.beliefs.items()}


class RearrangementPlannerSystem(LeafSystem):
    """Plans a rearrangement to bring ``goal_object`` to ``goal`` and plays it, replanning from
    the estimates when the plan's preconditions break (see the module docstring).

    .. pydrake_system::

        name: RearrangementPlannerSystem
        input_ports:
        - object_estimates
        - measured_arm_positions
        output_ports:
        - arm_position_command
        - hand_preshape
        - robot_positions
        - held
        - pushed
        - plan_status

    Input ``object_estimates``: :class:`~drake_push.systems.planner_io.ObjectEstimates` (objects
    absent keep the world's pose and uncertainty). Input ``measured_arm_positions`` (7, rad).
    Output ``arm_position_command`` (7, rad): the plan's arm configuration now (the held one
    after a failure). Output ``hand_preshape`` (2: spread, proximal rad). Output
    ``robot_positions``: arm then hand joint positions, what the kinematic station's
    ``robot_positions`` takes. Outputs ``held`` and ``pushed`` (1 each): indices in
    ``object_names`` or -1. Output ``plan_status``: :class:`~drake_push.systems.planner_io.PlanStatus`.
    Outputs depend on time and state only (no direct feedthrough), so the estimator that reads
    the station which this system drives closes the loop without an algebraic loop.
    """

    def __init__(self, world: WorldModel, plant, robot, object_names: list[str], goal_object: str,
                 goal: Goal | None = None, *, planner: str = "pushing", goto: str = "rrt",
                 p_leave: float = 1.0, seed: int = 0, budget_s: float = BUDGET_S,
                 period: float = 0.1) -> None:
        super().__init__()
        self._world, self._plant, self._robot = world, plant, robot
        self._names = list(object_names)
        self._goal_object, self._goal = goal_object, goal
        self._opts = {"planner": planner, "goto": goto, "p_leave": p_leave, "seed": seed,
                      "budget_s": budget_s}
        self._model = RobotPlanningModel(world, OPEN_HAND, include_objects=False)  # FK for the timing
        self._scratch = plant.CreateDefaultContext()
        q0 = np.asarray(WAM_HOME if world.initial_arm_q is None else world.initial_arm_q, dtype=float)
        self._state = self.DeclareAbstractState(AbstractValue.Make(PlannerState(None, q0, PlanStatus())))
        self._estimates = self.DeclareAbstractInputPort("object_estimates",
                                                        AbstractValue.Make(ObjectEstimates()))
        self._measured = self.DeclareVectorInputPort("measured_arm_positions", 7)
        deps = {self.time_ticket(), self.abstract_state_ticket(self._state)}
        n_hand = plant.num_positions(robot.hand)
        self.DeclareVectorOutputPort("arm_position_command", BasicVector(7), self._calc_arm, deps)
        self.DeclareVectorOutputPort("hand_preshape", BasicVector(2), self._calc_preshape, deps)
        self.DeclareVectorOutputPort("robot_positions", BasicVector(7 + n_hand), self._calc_robot, deps)
        self.DeclareVectorOutputPort("held", BasicVector(1), self._calc_held, deps)
        self.DeclareVectorOutputPort("pushed", BasicVector(1), self._calc_pushed, deps)
        self.DeclareAbstractOutputPort("plan_status", lambda: AbstractValue.Make(PlanStatus()),
                                       self._calc_status, deps)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)

    # planning ---------------------------------------------------------------------------------
    def plan_state(self, context: Context) -> PlannerState:
        return context.get_abstract_state(self._state).get_value()

    def _plan(self, world: WorldModel, t: float, previous: PlannerState, replan: bool, reason: str = ""
              ) -> PlannerState:
        """A planning call in ``world`` at time ``t``; on failure (or an exception) the state that
        holds the arm and says why."""
        st = previous.status
        t0 = time.perf_counter()
        replans = st.replans + (1 if replan else 0)
        try:
            plan, ctx, _ = plan_feedback(world, self._goal_object, self._goal, reuse=previous.ctx,
                                         **self._opts)
        except Exception as e:  # never raise inside the simulation: a failed status instead
            plan, ctx = None, previous.ctx
            why = f"planning raised {type(e).__name__}: {e}"
        plan_s = (*st.plan_s, time.perf_counter() - t0)
        if plan is None or not plan.success:
            why = why if plan is None else plan.reason
            status = PlanStatus("hold", False, why, replans, True, plan_s)
            return PlannerState(None, previous.q_hold, status, ctx)
        motion, timeline = rearrangement_motion(plan, hand_pose=self._model.hand_pose)
        times = np.asarray(motion.times, dtype=float) - motion.times[0]
        played = Played(plan, world, t, times, np.asarray(motion.q_arm), timeline)
        status = PlanStatus(timeline.captions[0], True, reason, replans, False, plan_s)
        return PlannerState(played, previous.q_hold, status, ctx)

    def _world_from(self, context: Context, base: WorldModel) -> tuple[WorldModel, Observation | None]:
        est = self._estimates.Eval(context)
        if not est.beliefs:
            return dc.replace(base, initial_arm_q=list(self._measured.Eval(context))), None
        beliefs = _beliefs(est)
        spread = [np.std(b[:, :2], axis=0).max() for b in beliefs.values() if len(b) > 1]
        th = [np.std(b[:, 2]) for b in beliefs.values() if len(b) > 1]
        seen = Observation(beliefs, float(max(spread, default=0.0)), float(max(th, default=0.0)),
                           max(len(b) for b in beliefs.values()))
        return observed_world(base, seen, self._measured.Eval(context)), seen

    def _initialize(self, context: Context, state) -> None:
        world, _ = self._world_from(context, self._world)
        q = np.asarray(self._measured.Eval(context), dtype=float)
        start = PlannerState(None, q, PlanStatus())
        planned = self._plan(world, context.get_time(), start, False)
        state.get_mutable_abstract_state(self._state).set_value(planned)

    def _update(self, context: Context, state) -> None:
        cur = self.plan_state(context)
        p = cur.played
        if p is None or cur.status.finished:
            return
        t = context.get_time() - p.t0
        tl = p.timeline
        for k in manipulation_indices(p.plan):
            if k <= p.checked or tl.steps[k][1] > t or p.plan.steps[k].object == self._goal_object:
                continue
            try:
                world, seen = self._world_from(context, p.world)
                broken = None if seen is None else broken_precondition(p.plan, p.world, k, seen)
            except Exception as e:  # an estimate the checks cannot read: hold the arm, say why
                q = np.asarray(self._measured.Eval(context), dtype=float)
                why = f"could not read the estimates ({type(e).__name__}: {e})"
                new = PlannerState(None, q, dc.replace(cur.status, action="hold", ok=False, reason=why,
                                                       finished=True), cur.ctx)
                state.get_mutable_abstract_state(self._state).set_value(new)
                return
            if broken is not None:
                q = np.asarray(self._measured.Eval(context), dtype=float)
                new = self._plan(world, context.get_time(), dc.replace(cur, q_hold=q), True,
                                 reason=f"replanned: {broken}")
                state.get_mutable_abstract_state(self._state).set_value(new)
                return
            p = dc.replace(p, checked=k)
        step = tl.step_at(t)
        done = t >= tl.t_end
        status = dc.replace(cur.status, action="done" if done else tl.captions[max(step, 0)], finished=done)
        state.get_mutable_abstract_state(self._state).set_value(dc.replace(cur, played=p, status=status))

    # outputs ----------------------------------------------------------------------------------
    def _now(self, context: Context) -> tuple[np.ndarray, Preshape, str | None, str | None]:
        cur = self.plan_state(context)
        p = cur.played
        if p is None:
            return cur.q_hold, Preshape(0.0, 0.0), None, None
        t = context.get_time() - p.t0
        q = np.array([np.interp(t, p.times, p.q_arm[:, j]) for j in range(7)])
        return q, p.timeline.preshape_at(t), p.timeline.held_at(t), p.timeline.pushed_at(t)

    def _index(self, name: str | None) -> float:
        return float(NOTHING if name is None or name not in self._names else self._names.index(name))

    def _calc_arm(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._now(context)[0])

    def _calc_preshape(self, context: Context, output: BasicVector) -> None:
        pre = self._now(context)[1]
        output.SetFromVector([pre.spread, pre.proximal])

    def _calc_robot(self, context: Context, output: BasicVector) -> None:
        q, pre, _, _ = self._now(context)
        set_hand(self._plant, self._scratch, self._robot, pre.spread, pre.proximal)
        output.SetFromVector(np.concatenate([q, self._plant.GetPositions(self._scratch, self._robot.hand)]))

    def _calc_held(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._index(self._now(context)[2]))

    def _calc_pushed(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._index(self._now(context)[3]))

    def _calc_status(self, context: Context, output) -> None:
        output.set_value(self.plan_state(context).status)
