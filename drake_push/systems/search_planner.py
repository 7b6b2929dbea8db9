"""The object-search planner (thesis ch. 5) as a Drake system that plans inside the diagram: the
order in which to remove the visible objects to find a hidden target, replanned when the
estimates show an object nobody knew of (thesis 5.7).

It decides which object to remove next; it does not move the arm itself (the removal motions are
the search demo's, ``demos/search.py``): its arm command holds the measured configuration and a
``removing`` output names the object to remove. An object counts as removed when it leaves the
estimates or moves more than :data:`MOVED_XY` from where it was planned; then the next one is
due. A planning call that fails (or raises) sets ``ok = False`` with the reason; nothing raises
inside the simulation.
"""

from __future__ import annotations

import dataclasses as dc
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_push.core.objects import ObjectType
from drake_push.core.world import WorldModel
from drake_push.planning.search.geometry import CandidateGrid, ReachModel, search_problem
from drake_push.planning.search.planners import solve
from drake_push.systems.held_objects import NOTHING
from drake_push.systems.planner_io import ObjectEstimates, PlanStatus

#: An object planned for removal that moved this far (m) counts as removed.
MOVED_XY = 0.05


@dc.dataclass(frozen=True)
class SearchState:
    """The plan (removal order still to do), the planar poses it was planned with, the objects
    known to it, the status."""

    order: tuple[str, ...]
    planned_at: dict
    known: frozenset[str]
    status: PlanStatus

    def __deepcopy__(self, memo):  # immutable: Drake's state copies may share it
        return self


class SearchPlannerSystem(LeafSystem):
    """Plans and tracks an object search for ``target`` (see the module docstring).

    .. pydrake_system::

        name: SearchPlannerSystem
        input_ports:
        - object_estimates
        - measured_arm_positions
        output_ports:
        - arm_position_command
        - removing
        - plan_status

    Input ``object_estimates``: :class:`~drake_push.systems.planner_io.ObjectEstimates` of the
    objects the robot sees (the target never among them until found). Input
    ``measured_arm_positions`` (7, rad). Output ``arm_position_command`` (7): the measured arm,
    held. Output ``removing`` (1): the index in ``object_names`` of the object to remove now, -1
    when none. Output ``plan_status``: :class:`~drake_push.systems.planner_io.PlanStatus`
    (``action`` "remove NAME", "done" when the plan is through). State: abstract, updated every
    ``period`` s.
    """

    def __init__(self, world: WorldModel, target: ObjectType, object_names: list[str], *,
                 algorithm: str = "cc", grid: CandidateGrid = CandidateGrid(),  # noqa: B008
                 reach: ReachModel = ReachModel(), seed: int = 0, period: float = 0.1) -> None:  # noqa: B008
        super().__init__()
        if world.camera is None:
            raise ValueError("SearchPlannerSystem: the world needs a camera")
        self._world, self._target = world, target
        self._names = list(object_names)
        self._opts = (algorithm, grid, reach, seed)
        empty = SearchState((), {}, frozenset(), PlanStatus())
        self._state = self.DeclareAbstractState(AbstractValue.Make(empty))
        self._estimates = self.DeclareAbstractInputPort("object_estimates",
                                                        AbstractValue.Make(ObjectEstimates()))
        self._measured = self.DeclareVectorInputPort("measured_arm_positions", 7)
        deps = {self.abstract_state_ticket(self._state)}
        self.DeclareVectorOutputPort("arm_position_command", BasicVector(7), self._calc_arm,
                                     {self.input_port_ticket(self._measured.get_index())})
        self.DeclareVectorOutputPort("removing", BasicVector(1), self._calc_removing, deps)
        self.DeclareAbstractOutputPort("plan_status", lambda: AbstractValue.Make(PlanStatus()),
                                       self._calc_status, deps)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)

    def search_state(self, context: Context) -> SearchState:
        return context.get_abstract_state(self._state).get_value()

    def _plan(self, est: ObjectEstimates, previous: SearchState, replan: bool, why: str = "") -> SearchState:
        algorithm, grid, reach, seed = self._opts
        st = previous.status
        t0 = time.perf_counter()
        known = {n: est.mean(n) for n in est.beliefs if n in self._world.objects}
        try:
            objects = {n: dc.replace(self._world.objects[n], pose=np.asarray(p, dtype=float))
                       for n, p in known.items()}
            world = dc.replace(self._world, objects=objects)
            scene = search_problem(world, self._world.camera, self._target, grid, reach)
            result = solve(scene.problem, algorithm, seed=seed)
            ok, reason, order = bool(result.success), result.reason, tuple(result.order)
        except Exception as e:  # never raise inside the simulation
            ok, reason, order = False, f"search planning failed: {type(e).__name__}: {e}", ()
        plan_s = (*st.plan_s, time.perf_counter() - t0)
        replans = st.replans + (1 if replan else 0)
        if not ok:
            status = PlanStatus("hold", False, reason, replans, True, plan_s)
            return SearchState((), {}, frozenset(known), status)
        action = f"remove {order[0]}" if order else "done"
        status = PlanStatus(action, True, why, replans, not order, plan_s)
        return SearchState(order, {n: known[n] for n in order}, frozenset(known), status)

    def _initialize(self, context: Context, state) -> None:
        est = self._estimates.Eval(context)
        planned = self._plan(est, self.search_state(context), False)
        state.get_mutable_abstract_state(self._state).set_value(planned)

    def _update(self, context: Context, state) -> None:
        cur = self.search_state(context)
        if cur.status.finished:
            return
        est = self._estimates.Eval(context)
        new = sorted(set(est.beliefs) & set(self._world.objects) - cur.known)
        if new:  # thesis 5.7: an object nobody knew of changes visibility and accessibility
            planned = self._plan(est, cur, True, f"replanned: {', '.join(new)} came into view")
            state.get_mutable_abstract_state(self._state).set_value(planned)
            return
        order = list(cur.order)
        while order:
            n = order[0]
            gone = n not in est.beliefs or np.hypot(*(est.mean(n)[:2] - cur.planned_at[n][:2])) > MOVED_XY
            if not gone:
                break
            order.pop(0)
        if len(order) != len(cur.order):
            status = dc.replace(cur.status, action=f"remove {order[0]}" if order else "done",
                                finished=not order)
            state.get_mutable_abstract_state(self._state).set_value(
                dc.replace(cur, order=tuple(order), status=status))

    def _calc_arm(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._measured.Eval(context))

    def _calc_removing(self, context: Context, output: BasicVector) -> None:
        order = self.search_state(context).order
        output.SetAtIndex(0, float(self._names.index(order[0]) if order and order[0] in self._names
                                   else NOTHING))

    def _calc_status(self, context: Context, output) -> None:
        output.set_value(self.search_state(context).status)
