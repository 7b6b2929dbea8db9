"""Reconfigure (Algorithm 2) on stub actions whose volumes say which objects they penetrate: the
search's order, monotonicity, backtracking, budget and failure reasons, independent of geometry."""

import pytest

from drake_push import DIAGRAMS_DIR
from drake_push.core.robot_facts import OPEN_HAND
from drake_push.planning.rearrangement.action import ActionPlan, AwayGoal, InHand, Segment, failed
from drake_push.planning.rearrangement.context import Budget, RearrangementContext
from drake_push.planning.rearrangement.reconfigure import ActionLibrary, Reconfigure
from drake_push.planning.volumes import union
from drake_push.scenario.resolve import load_world


@pytest.fixture(scope="module")
def ctx():
    return RearrangementContext(load_world(DIAGRAMS_DIR / "table_push.yaml"))


def stub(ctx, touches: dict[str, list[str]], fails: set[str] = frozenset(), calls: list | None = None):
    """An action whose volume is the union of the volumes of the objects ``touches[o]``."""

    def act(c, o, goal, avoid, skip=0):
        if skip:
            return failed("sweep", o, "no alternative")
        if calls is not None:
            calls.append((o, type(goal).__name__, tuple(avoid)))
        if o in fails:
            return failed("sweep", o, f"{o} is stuck")
        names = touches.get(o, [])
        vol = union([c.volumes[n] for n in names]) if names else c.grid.empty()
        if vol.intersects(c.avoid_volume(avoid)):
            return failed("sweep", o, "would hit an avoided object")
        return ActionPlan(success=True, action="sweep", object=o, planner="sweep",
                          segments=[Segment(c.q_home, OPEN_HAND, "sweep", pushed=o)], volume=vol,
                          penetrated=c.penetrated(vol, exclude=[o, *avoid]))
    return act


def test_blockers_are_moved_first_in_a_valid_order(ctx):
    touches = {"target": ["can", "shaker"], "can": ["shaker"]}
    calls = []
    lib = ActionLibrary("t", grasp=(("push_grasp", stub(ctx, touches, calls=calls)),),
                        movers=(("sweep", stub(ctx, touches, calls=calls)),))
    r = Reconfigure(ctx, lib, Budget(30, 50)).run("target", InHand())
    assert r.steps is not None, r.failure.text()
    order = [s.object for s in r.steps if s.action != "goto"]
    assert order[-1] == "target" and set(order) == {"target", "can", "shaker"}
    assert order.index("shaker") < order.index("can")  # can's action penetrates the shaker
    assert r.steps[0].action == "goto"  # from the initial configuration
    # monotone: every later call avoids the objects already planned
    assert all("target" in avoid for o, _, avoid in calls if o != "target")
    # the planning steps run backwards from the goal, each with the NGR of those before
    assert r.planning_steps[0].object == "target"
    assert r.planning_steps[0].ngr is None and r.planning_steps[1].ngr is not None
    assert isinstance(r.planning_steps[1].goal, AwayGoal)


def test_backtracks_over_actions_and_orderings(ctx):
    touches = {"target": ["can", "shaker"]}
    second = stub(ctx, touches)
    lib = ActionLibrary("t", grasp=(("push_grasp", stub(ctx, touches)),),
                        movers=(("sweep", stub(ctx, touches, fails={"can"})), ("pickup", second)))
    r = Reconfigure(ctx, lib, Budget(30, 50)).run("target", InHand())
    assert r.steps is not None
    kinds = {s.object: s.action for s in r.steps if s.action != "goto"}
    assert set(kinds) == {"target", "can", "shaker"}


def test_a_blocker_that_cannot_move_is_named(ctx):
    touches = {"target": ["can"]}
    lib = ActionLibrary("t", grasp=(("push_grasp", stub(ctx, touches)),),
                        movers=(("sweep", stub(ctx, touches, fails={"can"})),))
    r = Reconfigure(ctx, lib, Budget(30, 50)).run("target", InHand())
    assert r.steps is None
    assert r.failure.object == "can" and "can is stuck" in r.failure.text()


def test_cycles_are_refused_by_monotonicity(ctx):
    # the can's only action would push the target, which is already planned: no plan
    touches = {"target": ["can"], "can": ["target"]}
    lib = ActionLibrary("t", grasp=(("push_grasp", stub(ctx, touches)),),
                        movers=(("sweep", stub(ctx, touches)),))
    r = Reconfigure(ctx, lib, Budget(30, 50)).run("target", InHand())
    assert r.steps is None and r.failure.object == "can"


def test_node_budget_stops_the_search(ctx):
    touches = {"target": ["can", "shaker", "poptarts"]}
    lib = ActionLibrary("t", grasp=(("push_grasp", stub(ctx, touches)),),
                        movers=(("sweep", stub(ctx, touches, fails={"can", "shaker", "poptarts"})),))
    r = Reconfigure(ctx, lib, Budget(30, 2)).run("target", InHand())
    assert r.steps is None and r.stopped and "node budget" in r.stopped


def test_an_action_that_disturbs_nothing_goes_first(ctx):
    # the first grasp in library order pushes the can; the second disturbs nothing: it is taken,
    # and the can is never planned for
    calls = []
    lib = ActionLibrary("t", grasp=(("push_grasp", stub(ctx, {"target": ["can"]}, calls=calls)),
                                    ("static_grasp", stub(ctx, {}, calls=calls))),
                        movers=(("sweep", stub(ctx, {}, calls=calls)),))
    r = Reconfigure(ctx, lib, Budget(30, 50)).run("target", InHand())
    assert r.steps is not None, r.failure.text()
    assert {s.object for s in r.steps if s.action != "goto"} == {"target"}
    assert [o for o, _, _ in calls] == ["target", "target"]  # both grasps planned, no blocker
    # with only the disturbing grasp, the can is moved first
    lib = ActionLibrary("t", grasp=(("push_grasp", stub(ctx, {"target": ["can"]})),),
                        movers=(("sweep", stub(ctx, {})),))
    r = Reconfigure(ctx, lib, Budget(30, 50)).run("target", InHand())
    assert [s.object for s in r.steps if s.action != "goto"] == ["can", "target"]


def test_kinds_after_one_that_disturbs_nothing_are_not_planned(ctx):
    # the first grasp disturbs nothing: the second is never planned (lazy best-first)
    first, second = [], []
    lib = ActionLibrary("t", grasp=(("push_grasp", stub(ctx, {}, calls=first)),
                                    ("static_grasp", stub(ctx, {}, calls=second))),
                        movers=(("sweep", stub(ctx, {})),))
    r = Reconfigure(ctx, lib, Budget(30, 50)).run("target", InHand())
    assert r.steps is not None, r.failure.text()
    assert len(first) == 1 and second == []
    # a first kind that disturbs the can: the second is planned and, adding nothing, taken first
    first, second = [], []
    lib = ActionLibrary("t", grasp=(("push_grasp", stub(ctx, {"target": ["can"]}, calls=first)),
                                    ("static_grasp", stub(ctx, {}, calls=second))),
                        movers=(("sweep", stub(ctx, {})),))
    r = Reconfigure(ctx, lib, Budget(30, 50)).run("target", InHand())
    assert len(first) == 1 and len(second) == 1
    assert {s.object for s in r.steps if s.action != "goto"} == {"target"}


def test_the_narrow_pass_skips_alternatives_that_repeat_a_dead_end(ctx):
    # the grasp has two plans, both pushing the can, which cannot move: the narrow pass recurses on
    # the can for the first only; the whole search after it, for both; the failure names the can
    def grasp(c, o, goal, avoid, skip=0):
        vol = c.volumes["can"]
        return ActionPlan(success=True, action="push_grasp", object=o, planner="push_grasp",
                          segments=[Segment(c.q_home, OPEN_HAND, "push", pushed=o)], volume=vol,
                          penetrated=c.penetrated(vol, exclude=[o, *avoid]))
    calls = []
    lib = ActionLibrary("t", grasp=(("push_grasp", grasp),),
                        movers=(("sweep", stub(ctx, {}, fails={"can"}, calls=calls)),))
    r = Reconfigure(ctx, lib, Budget(30, 50)).run("target", InHand())
    assert r.steps is None and r.failure.object == "can"
    assert [o for o, _, _ in calls] == ["can"] * 3  # 1 in the narrow pass, 2 in the whole search
