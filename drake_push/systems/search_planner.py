"""The object-search planner (thesis ch. 5) as a Drake system that plans inside the diagram: the
order in which to remove the visible objects to find a hidden target, replanned when the
estimates show an object nobody knew of (thesis 5.7), and, given the robot's planning model and
a placement support, the arm motion of each removal.

Each removal is planned when it becomes due, from the measured arm (at the look pose after the
previous one) and the object's estimate: :func:`~drake_push.planning.search.removal.removal_motion`
reaches in along the object's lane, grasps, lifts, backs out, sets it down on the next free slot
of the placement support and returns to the look pose; the ``grasped`` output says which object
the hand holds meanwhile (for :class:`~drake_push.systems.held_objects.HeldObjects`). Without a
model the system only names the object to remove (``removing``) and holds the arm. An object
counts as removed when it leaves the estimates or moves more than :data:`MOVED_XY` from where it
was planned; then the next one is due. New objects in view are taken in only at the look pose,
between removals (the camera looks there). A planning call that fails (or raises) sets
``ok = False`` with the reason and holds the arm; nothing raises inside the simulation.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context

from drake_push.core.objects import ObjectType
from drake_push.core.robot_facts import PUSH_PRESHAPE
from drake_push.core.world import Support, WorldModel
from drake_push.planning.grasp_motion import HOLD_S
from drake_push.planning.search.geometry import CandidateGrid, ReachModel, search_problem
from drake_push.planning.search.planners import solve
from drake_push.planning.search.removal import (
    LOOK_Q,
    RemovalError,
    RemovalMotion,
    placement_surface,
    removal_motion,
)
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.plant.robot import WamBh280
from drake_push.plant.trajectory import robot_trajectory
from drake_push.systems.held_objects import NOTHING
from drake_push.systems.planner_io import ObjectEstimates, PlanStatus
from drake_push.systems.planner_systems import Execution, PlannerSystem

#: An object planned for removal that moved this far (m) counts as removed.
MOVED_XY = 0.05


@dc.dataclass(frozen=True)
class SearchState:
    """The plan (removal order still to do), the planar poses it was planned with, the objects
    known to it, the status; ``held``: (times (s), object index) of the current removal's motion,
    the index the hand holds from each time on; ``slots``: placement slots used so far."""

    order: tuple[str, ...]
    planned_at: dict
    known: frozenset[str]
    status: PlanStatus = dc.field(default_factory=PlanStatus)
    held: tuple[tuple[float, ...], tuple[int, ...]] = ((), ())
    slots: int = 0

    def __deepcopy__(self, memo):  # immutable: Drake's state copies may share it
        return self


class SearchPlannerSystem(PlannerSystem):
    """Plans and carries out an object search for ``target`` (see the module docstring).

    .. pydrake_system::

        name: SearchPlannerSystem
        input_ports:
        - object_estimates
        - measured_arm_positions
        output_ports:
        - robot_positions
        - arm_desired_state
        - hand_desired_state
        - plan_status
        - removing
        - grasped

    Input ``object_estimates``: :class:`~drake_push.systems.planner_io.ObjectEstimates` of the
    objects the robot sees (the target never among them until found). Input
    ``measured_arm_positions`` (7, rad). Outputs ``robot_positions``, ``arm_desired_state``,
    ``hand_desired_state`` as :class:`~drake_push.systems.planner_systems.PlannerSystem` (the
    removal's motion; the measured arm, held, without a ``model``). Output ``removing`` (1): the
    index in ``object_names`` of the object being removed, -1 when none. Output ``grasped`` (1):
    the index in ``object_names`` of the object in the hand, -1 when none. Output
    ``plan_status``: :class:`~drake_push.systems.planner_io.PlanStatus` (``action`` "remove
    NAME", "done" when the plan is through). State: abstract, checked every ``check_period`` s.

    ``model``: the robot's planning model of ``world``'s furniture (IK and collision checks of
    the motion); ``place_support``: where removed objects go (needed with ``model``), its
    slots those :func:`~drake_push.planning.search.removal.placement_surface` finds;
    ``look_q``: the arm's look pose (default ``world.initial_arm_q`` or LOOK_Q).
    """

    def __init__(self, plant: MultibodyPlant, robot: WamBh280, world: WorldModel, target: ObjectType,
                 object_names: list[str], *, model: RobotPlanningModel | None = None,
                 place_support: Support | None = None, look_q: np.ndarray | None = None,
                 algorithm: str = "cc", grid: CandidateGrid = CandidateGrid(),  # noqa: B008
                 reach: ReachModel = ReachModel(), seed: int = 0,  # noqa: B008
                 check_period: float = 0.1) -> None:
        if world.camera is None:
            raise ValueError("SearchPlannerSystem: the world needs a camera")
        if model is not None and place_support is None:
            raise ValueError("SearchPlannerSystem: a model needs a place_support for the removed objects")
        default_look = world.initial_arm_q if world.initial_arm_q is not None else LOOK_Q
        self._look_q = np.asarray(default_look if look_q is None else look_q, dtype=float)
        super().__init__(plant, robot, check_period=check_period, q_start=self._look_q)
        self._world, self._target = world, target
        self._names = list(object_names)
        self._opts = (algorithm, grid, reach, seed)
        self._model, self._support = model, place_support
        self._slots = (placement_surface(place_support, model).slots() if model is not None
                       else np.zeros((0, 2)))
        deps = {self.time_ticket(), self.abstract_state_ticket(self._state)}
        self.DeclareVectorOutputPort("removing", BasicVector(1), self._calc_removing, deps)
        self.DeclareVectorOutputPort("grasped", BasicVector(1), self._calc_grasped, deps)

    # --- what the ports read ----------------------------------------------------------------------
    def search_state(self, context: Context) -> SearchState:
        """The search's state, its status the execution's."""
        ex = self.execution(context)
        st = ex.result if isinstance(ex.result, SearchState) else SearchState((), {}, frozenset())
        return dc.replace(st, status=ex.status)

    def _calc_removing(self, context: Context, output: BasicVector) -> None:
        st = self.search_state(context)
        due = st.order[0] if st.order and st.status.ok and not st.status.finished else None
        output.SetAtIndex(0, float(self._names.index(due) if due in self._names else NOTHING))

    def _calc_grasped(self, context: Context, output: BasicVector) -> None:
        times, held = self.search_state(context).held
        k = int(np.searchsorted(times, context.get_time(), side="right")) - 1
        output.SetAtIndex(0, float(held[k]) if 0 <= k < len(held) else float(NOTHING))

    # --- planning ---------------------------------------------------------------------------------
    def plan(self, estimates: ObjectEstimates, q_arm: np.ndarray, t: float, slots: int = 0) -> Execution:
        """Search the removal order from ``estimates`` and plan the first removal's motion
        (``slots``: placement slots already used)."""
        algorithm, grid, reach, seed = self._opts
        known = {n: estimates.mean(n) for n in estimates.beliefs if n in self._world.objects}
        objects = {n: dc.replace(self._world.objects[n], pose=np.asarray(p, dtype=float))
                   for n, p in known.items()}
        scene = search_problem(dc.replace(self._world, objects=objects), self._world.camera, self._target,
                               grid, reach)
        result = solve(scene.problem, algorithm, seed=seed)
        if not result.success:
            return self.hold(q_arm, PUSH_PRESHAPE, t, PlanStatus(ok=False, reason=result.reason),
                             result=SearchState((), {}, frozenset(known)))
        order = tuple(result.order)
        st = SearchState(order, {n: known[n] for n in order}, frozenset(known), slots=slots)
        return self._next(st, estimates, q_arm, t, PlanStatus())

    def _next(self, st: SearchState, estimates: ObjectEstimates, q_arm: np.ndarray, t: float,
              status: PlanStatus) -> Execution:
        """The execution of the removal of ``st.order[0]`` from ``q_arm`` at ``t`` (the arm held
        when nothing is left to remove, or without a model)."""
        if not st.order:
            return self._still(q_arm, t, dc.replace(st, held=((), ())),
                               dc.replace(status, action="done", ok=True, finished=True))
        name = st.order[0]
        status = dc.replace(status, action=f"remove {name}", ok=True, finished=False)
        if self._model is None:
            return self._still(q_arm, t, st, status)
        if st.slots >= len(self._slots):
            return self.hold(q_arm, PUSH_PRESHAPE, t, dc.replace(
                status, ok=False, reason=f"the placement support {self._support.name} has no free slot left "
                                         f"for {name} ({len(self._slots)} slots the arm reaches)"), result=st)
        obj = dc.replace(self._world.objects[name], pose=np.asarray(estimates.mean(name), dtype=float)
                         if name in estimates.beliefs else st.planned_at[name])
        x, y = self._slots[st.slots]
        motion = RemovalMotion()
        motion.add(0.0, np.asarray(q_arm, dtype=float), PUSH_PRESHAPE, NOTHING)
        try:
            removal_motion(self._model, motion, obj, self._names.index(name), np.array([x, y, 0.0]),
                           self._support, False, self._opts[2], self._look_q)
        except RemovalError as err:
            return self.hold(q_arm, PUSH_PRESHAPE, t, dc.replace(
                status, ok=False, reason=f"no arm motion to remove {name}: {err}"), result=st)
        motion.robot.times = [t + s for s in motion.robot.times]
        held = (tuple(motion.robot.times), tuple(int(h) for h in motion.held))
        return Execution(self._motion_trajectory(motion.robot), status, preshape=PUSH_PRESHAPE,
                         planned=dict(st.planned_at), result=dc.replace(st, held=held, slots=st.slots + 1))

    def _still(self, q_arm: np.ndarray, t: float, st: SearchState, status: PlanStatus) -> Execution:
        """The arm held at ``q_arm`` over a short hold, the search going on (not a failure)."""
        q = np.repeat(np.asarray(q_arm, dtype=float)[None], 2, axis=0)
        traj = robot_trajectory(self._plant, self._robot, [t, t + HOLD_S], q, [PUSH_PRESHAPE] * 2)
        return Execution(traj, status, preshape=PUSH_PRESHAPE, planned=dict(st.planned_at), result=st)

    @staticmethod
    def _action(ex: Execution, t: float) -> str:
        return ex.status.action  # "remove NAME" over the whole removal

    def check(self, context: Context, ex: Execution, estimates: ObjectEstimates, t: float
              ) -> Execution | None:
        """At the look pose (the removal's motion over): replan with objects that came into view;
        else, once the estimates show the due object removed, the next removal; else keep
        holding (waiting for the estimates)."""
        if self._model is not None and t < ex.t_end:
            return None  # (without a model there is no motion to wait for)
        st: SearchState = ex.result
        q = np.asarray(self._measured.Eval(context), dtype=float)
        new = sorted(set(estimates.beliefs) & set(self._world.objects) - st.known)
        if new:  # thesis 5.7: an object nobody knew of changes visibility and accessibility
            planned = self.replan(ex, estimates, q, t, lambda e, q, t: self.plan(e, q, t, st.slots))
            reason = f"replanned: {', '.join(new)} came into view"
            status = dc.replace(planned.status, reason=planned.status.reason or reason)
            return dc.replace(planned, status=status)
        order = list(st.order)
        while order and (order[0] not in estimates.beliefs or np.hypot(
                *(estimates.mean(order[0])[:2] - st.planned_at[order[0]][:2])) > MOVED_XY):
            order.pop(0)
        if len(order) != len(st.order):
            return self._next(dc.replace(st, order=tuple(order)), estimates, q, t, ex.status)
        return dc.replace(self._still(q, t, st, ex.status), stamp=ex.stamp)
