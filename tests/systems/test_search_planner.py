"""The object-search planner system driven by FixValue: plans the removal order at
initialisation, advances when the object to remove leaves the estimates, replans when an unknown
object comes into view, and reports a failure without raising."""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_push import DIAGRAMS_DIR
from drake_push.core.robot_facts import WAM_HOME
from drake_push.planning.search.geometry import search_problem
from drake_push.planning.search.planners import solve
from drake_push.scenario.resolve import load_world
from drake_push.systems.planner_io import ObjectEstimates
from drake_push.systems.search_planner import SearchPlannerSystem


@pytest.fixture(scope="module")
def scene():
    world = load_world(DIAGRAMS_DIR / "search_shelf.yaml")
    target = world.objects["shaker"]
    others = dc.replace(world, objects={n: o for n, o in world.objects.items() if n != "shaker"})
    return others, target


def _estimates(world, names, stamp=0):
    return ObjectEstimates.exact({n: world.objects[n].pose for n in names}, stamp)


def _system(world, target, estimates):
    sys = SearchPlannerSystem(world, target.type, list(world.objects))
    context = sys.CreateDefaultContext()
    sys.GetInputPort("measured_arm_positions").FixValue(context, np.asarray(WAM_HOME))
    sys.GetInputPort("object_estimates").FixValue(context, estimates)
    simulator = Simulator(sys, context)
    simulator.Initialize()
    return sys, context, simulator


def test_plans_the_order_the_planner_finds_and_advances_as_objects_are_removed(scene):
    world, target = scene
    hidden = "can_b"
    seen = [n for n in world.objects if n != hidden]
    sys, context, simulator = _system(world, target, _estimates(world, seen))
    st = sys.search_state(context)
    partial = dc.replace(world, objects={n: world.objects[n] for n in seen})
    want = solve(search_problem(partial, world.camera, target.type).problem, "cc").order
    assert st.status.ok and list(st.order) == list(want) and st.status.action == f"remove {want[0]}"
    assert sys.GetOutputPort("removing").Eval(context)[0] == list(world.objects).index(want[0])
    assert np.allclose(sys.GetOutputPort("arm_position_command").Eval(context), WAM_HOME)
    # the first object is removed: the next one is due
    fewer = [n for n in seen if n != want[0]]
    sys.GetInputPort("object_estimates").FixValue(context, _estimates(world, fewer, 1))
    simulator.AdvanceTo(0.25)
    st = sys.search_state(context)
    assert list(st.order) == list(want[1:]) and st.status.replans == 0
    # the hidden can comes into view: replan with it
    now = [n for n in world.objects if n != want[0]]
    sys.GetInputPort("object_estimates").FixValue(context, _estimates(world, now, 2))
    simulator.AdvanceTo(0.5)
    st = sys.search_state(context)
    assert st.status.replans == 1 and "can_b came into view" in st.status.reason
    assert hidden in st.known and want[0] not in st.order and len(st.status.plan_s) == 2


@pytest.mark.parametrize("x, why", [(9.0, "the target cannot be hidden"),
                                    (float("nan"), "search planning failed")])
def test_an_estimate_it_cannot_search_with_gives_a_failure_status(scene, x, why):
    world, target = scene
    bad = ObjectEstimates.exact({"can_a": np.array([x, 9.0, 0.0])})  # off every support, or not a number
    sys, context, simulator = _system(world, target, bad)
    simulator.AdvanceTo(0.3)  # must not raise
    status = sys.GetOutputPort("plan_status").Eval(context)
    assert not status.ok and status.finished and status.action == "hold" and why in status.reason
    assert sys.GetOutputPort("removing").Eval(context)[0] == -1
    assert np.allclose(sys.GetOutputPort("arm_position_command").Eval(context), WAM_HOME)
