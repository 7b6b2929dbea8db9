"""The object-search planner system: driven by FixValue it plans the removal order at
initialisation, advances when the object to remove leaves the estimates, replans when an unknown
object comes into view and reports a failure without raising; given the robot's model it plans
each removal's arm motion, and in a closed loop with HeldObjects it carries the objects to the
placement support one after another."""

import dataclasses as dc

import numpy as np
import pytest
import shapely
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_push import DIAGRAMS_DIR
from drake_push.core import se2
from drake_push.core.robot_facts import PUSH_PRESHAPE, WAM_HOME
from drake_push.planning.search.geometry import search_problem
from drake_push.planning.search.planners import solve
from drake_push.planning.search.removal import placement_support
from drake_push.plant.contents import add_plant_contents
from drake_push.plant.kinematics import RobotPlanningModel
from drake_push.scenario.resolve import load_world
from drake_push.systems.held_objects import HeldObjects
from drake_push.systems.planner_io import ObjectEstimates
from drake_push.systems.search_planner import MOVED_XY, SearchPlannerSystem


@pytest.fixture(scope="module")
def scene():
    world = load_world(DIAGRAMS_DIR / "search_shelf.yaml")
    target = world.objects["shaker"]
    others = dc.replace(world, objects={n: o for n, o in world.objects.items() if n != "shaker"})
    plant = MultibodyPlant(0.0)
    robot = add_plant_contents(plant, others)
    plant.Finalize()
    return others, target, plant, robot


@pytest.fixture(scope="module")
def model(scene):
    world, target, _, _ = scene
    return RobotPlanningModel(world, PUSH_PRESHAPE, include_objects=False), placement_support(world, target)


def _estimates(world, names, stamp=0, moved=None):
    poses = {n: world.objects[n].pose for n in names}
    poses.update(moved or {})
    return ObjectEstimates.exact(poses, stamp)


def _system(scene, estimates, **kwargs):
    world, target, plant, robot = scene
    sys = SearchPlannerSystem(plant, robot, world, target.type, list(world.objects), **kwargs)
    context = sys.CreateDefaultContext()
    sys.GetInputPort("measured_arm_positions").FixValue(context, np.asarray(WAM_HOME))
    sys.GetInputPort("object_estimates").FixValue(context, estimates)
    simulator = Simulator(sys, context)
    simulator.Initialize()
    return sys, context, simulator


def _arm(sys, context):
    return sys.GetOutputPort("robot_positions").Eval(context)[:7]


def test_plans_the_order_the_planner_finds_and_advances_as_objects_are_removed(scene):
    world, target, _, _ = scene
    hidden = "can_b"
    seen = [n for n in world.objects if n != hidden]
    sys, context, simulator = _system(scene, _estimates(world, seen))
    st = sys.search_state(context)
    partial = dc.replace(world, objects={n: world.objects[n] for n in seen})
    want = solve(search_problem(partial, world.camera, target.type).problem, "cc").order
    assert st.status.ok and list(st.order) == list(want) and st.status.action == f"remove {want[0]}"
    assert sys.GetOutputPort("removing").Eval(context)[0] == list(world.objects).index(want[0])
    assert np.allclose(_arm(sys, context), WAM_HOME)  # without a model: names the object, holds the arm
    assert sys.GetOutputPort("grasped").Eval(context)[0] == -1
    # the first object is removed: the next one is due
    fewer = [n for n in seen if n != want[0]]
    sys.GetInputPort("object_estimates").FixValue(context, _estimates(world, fewer, 1))
    simulator.AdvanceTo(0.25)
    st = sys.search_state(context)
    assert list(st.order) == list(want[1:]) and st.status.replans == 0
    assert st.status.action == f"remove {want[1]}" and not st.status.finished
    # the hidden can comes into view: replan with it
    now = [n for n in world.objects if n != want[0]]
    sys.GetInputPort("object_estimates").FixValue(context, _estimates(world, now, 2))
    simulator.AdvanceTo(0.5)
    st = sys.search_state(context)
    assert st.status.replans == 1 and "can_b came into view" in st.status.reason
    assert hidden in st.known and want[0] not in st.order and len(st.status.plan_s) == 2


@pytest.mark.parametrize("x, why", [(9.0, "the target cannot be hidden"), (float("nan"), "planner error")])
def test_an_estimate_it_cannot_search_with_gives_a_failure_status(scene, x, why):
    bad = ObjectEstimates.exact({"can_a": np.array([x, 9.0, 0.0])})  # off every support, or not a number
    sys, context, simulator = _system(scene, bad)
    simulator.AdvanceTo(0.3)  # must not raise
    status = sys.GetOutputPort("plan_status").Eval(context)
    assert not status.ok and status.finished and status.action == "hold" and why in status.reason
    assert sys.GetOutputPort("removing").Eval(context)[0] == -1
    assert np.allclose(_arm(sys, context), WAM_HOME)


def test_with_a_model_it_plans_each_removal_s_arm_motion_from_the_measured_arm(scene, model):
    world = scene[0]
    robot_model, support = model
    names = list(world.objects)
    sys, context, simulator = _system(scene, _estimates(world, names), model=robot_model,
                                      place_support=support)
    st = sys.search_state(context)
    first = st.order[0]
    ex = sys.execution(context)
    assert st.status.ok and st.status.action == f"remove {first}" and st.slots == 1
    assert np.allclose(_arm(sys, context), WAM_HOME)  # the motion starts where the arm is
    times, held = st.held
    grasp = [t for t, h in zip(times, held, strict=True) if h == names.index(first)]
    assert grasp and ex.t_end > grasp[-1] > grasp[0] > 0.0  # held over the carry, released before the end
    probe = context.Clone()
    probe.SetTime(0.5 * (grasp[0] + grasp[-1]))
    assert sys.GetOutputPort("grasped").Eval(probe)[0] == names.index(first)
    assert np.max(np.abs(_arm(sys, probe) - WAM_HOME)) > 0.3  # the arm is out reaching
    # at the look pose with the object where it was set down: the next removal, from the measured arm
    slot = sys._slots[0]
    placed = {first: np.array([slot[0], slot[1], 0.0])}
    assert np.hypot(*(placed[first][:2] - world.objects[first].pose[:2])) > MOVED_XY
    sys.GetInputPort("object_estimates").FixValue(context, _estimates(world, names, 1, placed))
    simulator.AdvanceTo(ex.t_end + 0.25)
    st = sys.search_state(context)
    assert st.status.ok and list(st.order[:1]) != [first] and st.slots == 2
    assert st.status.action == f"remove {st.order[0]}" and sys.execution(context).t_end > ex.t_end


class _Seen(LeafSystem):
    """Exact estimates of every object from HeldObjects' planar poses (a new stamp each update)."""

    def __init__(self, names):
        super().__init__()
        self._names = list(names)
        self._poses = self.DeclareVectorInputPort("object_poses", 3 * len(names))
        self.DeclareAbstractOutputPort("object_estimates", lambda: AbstractValue.Make(ObjectEstimates()),
                                       self._calc)

    def _calc(self, context, output):
        poses = np.asarray(self._poses.Eval(context)).reshape(-1, 3)
        stamp = round(context.get_time() * 10)
        output.set_value(ObjectEstimates.exact(dict(zip(self._names, poses, strict=True)), stamp))


def test_in_a_closed_loop_the_held_objects_go_to_the_placement_support(scene, model):
    world, target, plant, robot = scene
    robot_model, support = model
    names = list(world.objects)
    builder = DiagramBuilder()
    planner = builder.AddSystem(SearchPlannerSystem(plant, robot, world, target.type, names,
                                                    model=robot_model, place_support=support))
    X0 = [se2.to_transform(world.objects[n].pose, world.objects[n].z) for n in names]
    held = builder.AddSystem(HeldObjects(plant, robot, names, X0))
    seen = builder.AddSystem(_Seen(names))
    builder.Connect(planner.GetOutputPort("robot_positions"), held.GetInputPort("robot_positions"))
    builder.Connect(planner.GetOutputPort("grasped"), held.GetInputPort("grasped"))
    builder.Connect(held.GetOutputPort("object_poses"), seen.get_input_port())
    builder.Connect(seen.get_output_port(), planner.GetInputPort("object_estimates"))
    arm = builder.AddSystem(_ArmOf(plant.num_positions(robot.arm) + plant.num_positions(robot.hand)))
    builder.Connect(planner.GetOutputPort("robot_positions"), arm.get_input_port())
    builder.Connect(arm.get_output_port(), planner.GetInputPort("measured_arm_positions"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    context = planner.GetMyContextFromRoot(simulator.get_context())
    order = planner.search_state(context).order
    assert len(order) >= 2
    first_end = planner.execution(context).t_end
    simulator.AdvanceTo(first_end + 0.3)
    st = planner.search_state(context)
    hctx = held.GetMyContextFromRoot(simulator.get_context())
    poses = held.GetOutputPort("object_poses").Eval(hctx).reshape(-1, 3)
    moved = poses[names.index(order[0])]
    assert support.region_W.contains(shapely.Point(moved[:2]))  # set down on the support
    assert st.status.ok and st.slots == 2 and st.order[0] != order[0]


class _ArmOf(LeafSystem):
    """The arm's 7 positions of a robot_positions vector (the kinematic robot follows exactly)."""

    def __init__(self, n):
        super().__init__()
        self.DeclareVectorInputPort("robot_positions", n)
        self.DeclareVectorOutputPort("arm", 7, self._calc)

    def _calc(self, context, output):
        output.SetFromVector(self.get_input_port().Eval(context)[:7])
