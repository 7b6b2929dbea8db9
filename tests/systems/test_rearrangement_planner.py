"""The rearrangement planner system driven by FixValue: plans at initialisation, plays the plan,
replans when the estimates break the plan's preconditions, and holds the arm with a failure
status (never raising) when it cannot plan."""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_push import DIAGRAMS_DIR
from drake_push.core.robot_facts import WAM_HOME
from drake_push.planning.rearrangement.action import InHand
from drake_push.scenario.resolve import load_world
from drake_push.station import make_station
from drake_push.systems.planner_io import ObjectEstimates
from drake_push.systems.rearrangement_planner import RearrangementPlannerSystem


@pytest.fixture(scope="module")
def world():
    """Fig. 7.1 without B: sweep A out of the can's way, then push-grasp the can."""
    w = load_world(DIAGRAMS_DIR / "feedback_fig7_1.yaml")
    return dc.replace(w, objects={n: o for n, o in w.objects.items() if n != "B"})


def _system(world, **kw):
    _, station = make_station(world, mode="kinematic")
    sys = RearrangementPlannerSystem(world, station.plant, station.robot, station.object_names, "can",
                                     InHand(), budget_s=kw.pop("budget_s", 20.0), **kw)
    context = sys.CreateDefaultContext()
    sys.GetInputPort("measured_arm_positions").FixValue(context, np.asarray(WAM_HOME))
    return sys, station, context


def _exact(world, **poses):
    return ObjectEstimates.exact({n: poses.get(n, o.pose) for n, o in world.objects.items()})


def test_an_estimate_it_cannot_plan_for_holds_the_arm_with_the_reason(world):
    sys, _, context = _system(world, budget_s=3.0)
    q = np.asarray(WAM_HOME) + 0.05
    sys.GetInputPort("measured_arm_positions").FixValue(context, q)
    # the can believed 3 m away: beyond reach (no push-grasp)
    sys.GetInputPort("object_estimates").FixValue(context, _exact(world, can=np.array([3.0, 0.0, 0.0])))
    simulator = Simulator(sys, context)
    simulator.Initialize()  # plans here; must not raise
    simulator.AdvanceTo(0.5)
    status = sys.GetOutputPort("plan_status").Eval(context)
    assert not status.ok and status.action == "hold" and status.finished and status.reason
    assert len(status.plan_s) == 1 and status.replans == 0
    assert np.allclose(sys.GetOutputPort("arm_position_command").Eval(context), q)
    assert sys.GetOutputPort("held").Eval(context)[0] == -1


def test_plans_at_initialisation_plays_and_replans_when_the_swept_object_stayed(world):
    sys, station, context = _system(world)
    sys.GetInputPort("object_estimates").FixValue(context, _exact(world))
    simulator = Simulator(sys, context)
    simulator.Initialize()
    st = sys.plan_state(context)
    assert st.status.ok, st.status.reason
    plan = st.played.plan
    assert [a.action + " " + a.object for a in plan.actions] == ["sweep A", "push_grasp can"]
    assert np.allclose(sys.GetOutputPort("arm_position_command").Eval(context), plan.steps[0].q_start)
    n_hand = station.plant.num_positions(station.robot.hand)
    assert sys.GetOutputPort("robot_positions").Eval(context).shape == (7 + n_hand,)
    # run to the end of the sweep: the estimates still put A where it stood (in the NGR)
    t_sweep = st.played.timeline.steps[1][1]
    sweeping = (st.played.timeline.steps[1][0] + t_sweep) / 2
    simulator.AdvanceTo(sweeping)
    assert sys.GetOutputPort("pushed").Eval(context)[0] == station.object_names.index("A")
    assert "sweep A" in sys.GetOutputPort("plan_status").Eval(context).action
    simulator.AdvanceTo(t_sweep + 0.25)
    status = sys.GetOutputPort("plan_status").Eval(context)
    assert status.ok and status.replans == 1 and len(status.plan_s) == 2
    assert status.reason.startswith("replanned: A is still in the negative goal region")
    replanned = sys.plan_state(context).played
    assert t_sweep <= replanned.t0 <= t_sweep + 0.1 + 1e-9  # at the first update after the sweep
    assert np.allclose(replanned.plan.steps[0].q_start, WAM_HOME)  # from the measured arm
