"""GoTo: RRT-Connect (OMPL) with the Drake checker, shortcutting, seeds, budgets, and the mode that
goes through movable objects and reports them."""

import itertools

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from drake_push import DIAGRAMS_DIR
from drake_push.core.errors import InputError
from drake_push.core.robot_facts import WAM_HOME, WAM_POSITION_LOWER, WAM_POSITION_UPPER
from drake_push.planning.goto import EDGE_STEP, GoToPlanner, GoToResult, HeldObject, shortcut
from drake_push.planning.result import PlanResult
from drake_push.planning.volumes import densify_path
from drake_push.scenario.resolve import load_world

HOME = np.array(WAM_HOME)
#: The hand 18 cm behind the juice bottle, palm towards it, 6 cm above the table (free; the straight
#: joint segment from HOME is not).
BEHIND_TARGET = np.array([0.7, 1.711, -1.228, 2.258, 0.324, -1.6, 2.971])
#: The hand where the soda can stands (in collision with the can only).
AT_CAN = np.array([0.136, 1.28, 0.411, 1.792, 0.24, -1.569, 1.163])


@pytest.fixture(scope="module")
def planner():
    return GoToPlanner(load_world(DIAGRAMS_DIR / "table_push.yaml"))


def test_the_scene_is_as_the_tests_assume(planner):
    m = planner.model
    assert m.collision_free(HOME) and m.collision_free(BEHIND_TARGET)
    assert not planner.path_free(np.array([HOME, BEHIND_TARGET]))
    assert {b for pair in m.colliding_bodies(AT_CAN) for b in pair} >= {"can", "bh_palm"}
    assert {b for pair in m.colliding_bodies(AT_CAN) for b in pair} & set(planner.world.objects) == {"can"}


def test_free_path_is_collision_free_at_the_checker_resolution(planner):
    result = planner.plan(HOME, BEHIND_TARGET, seed=0)
    assert isinstance(result, GoToResult) and isinstance(result, PlanResult)
    assert result.success, result.reason
    assert not result.through_movable
    path = result.path
    np.testing.assert_array_equal(path[0], HOME)
    np.testing.assert_array_equal(path[-1], BEHIND_TARGET)
    assert np.all(path >= WAM_POSITION_LOWER) and np.all(path <= WAM_POSITION_UPPER)
    # every configuration the checker's edge step visits, checked one by one
    assert planner.checker.edge_step_size() == EDGE_STEP
    for q in densify_path(planner.model, path):
        assert planner.model.collision_free(q)
    assert planner.model.path_collision_free(path)[0]
    assert len(path) <= result.raw_waypoints  # shortcutting never adds waypoints
    assert result.full_volume() is not None and result.full_volume().count > 0
    assert result.timings["total"] >= result.timings["rrt free"] > 0


def test_same_seed_same_path(planner):
    a = planner.plan(HOME, BEHIND_TARGET, seed=7, compute_volume=False)
    b = planner.plan(HOME, BEHIND_TARGET, seed=7, compute_volume=False)
    assert a.success and b.success
    np.testing.assert_array_equal(a.path, b.path)
    assert a.checks == b.checks


def test_blocked_by_a_movable_object_goes_through_it_and_reports_it(planner):
    free = planner.plan(HOME, AT_CAN, seed=0, penetrate="never")
    assert not free.success and "goal configuration in collision" in free.reason
    result = planner.plan(HOME, AT_CAN, seed=0, penetrate="if_blocked")
    assert result.success, result.reason
    assert result.through_movable
    assert "can" in result.penetrated
    assert planner.path_free(result.path, ignored=planner.world.objects)  # free of the immovable world
    assert not planner.path_free(result.path)
    # the filters are back: a later free query still sees the can
    assert not planner.plan(HOME, AT_CAN, penetrate="never").success


def test_avoided_objects_stay_obstacles(planner):
    result = planner.plan(HOME, AT_CAN, seed=0, penetrate="always", avoid=["can"])
    assert not result.success
    assert "through movable" in result.reason and "goal configuration in collision" in result.reason


def test_a_failure_reason_when_the_budget_is_exhausted(planner):
    result = planner.plan(HOME, BEHIND_TARGET, seed=0, max_checks=3, penetrate="never")
    assert not result.success and result.path.shape == (0, 7)
    assert "budget exhausted" in result.reason
    timed = planner.plan(HOME, BEHIND_TARGET, seed=0, time_limit=0.0, penetrate="never")
    assert not timed.success and "found no path in 0.00 s" in timed.reason


def test_straight_segment_when_free(planner):
    q = HOME + np.array([0.2, 0.1, 0.0, -0.1, 0.0, 0.1, 0.0])
    result = planner.plan(HOME, q, compute_volume=False)
    assert result.success and len(result.path) == 2 and result.raw_waypoints == 2


def test_shortcut_keeps_a_free_path_free_and_shortens_it():
    def free(a, b):  # a wall at x0 in [-0.1, 0.1] for |x1| < 1
        t = np.linspace(0, 1, 50)[:, None]
        q = a + t * (b - a)
        return not np.any((np.abs(q[:, 0]) < 0.1) & (np.abs(q[:, 1]) < 1))

    detour = np.array([[-1, 0], [-1, 1.5], [-0.5, 1.5], [0, 1.5], [0.5, 1.5], [1, 1.5], [1, 0]], float)
    out = shortcut(detour, free, np.random.default_rng(0), tries=50)
    assert all(free(a, b) for a, b in itertools.pairwise(out))
    length = lambda p: np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))  # noqa: E731
    assert length(out) < length(detour) and len(out) < len(detour)
    np.testing.assert_array_equal(out[[0, -1]], detour[[0, -1]])


def test_bad_input(planner):
    with pytest.raises(InputError):
        planner.plan(HOME, BEHIND_TARGET, penetrate="sometimes")
    with pytest.raises(InputError):
        planner.plan(HOME[:6], BEHIND_TARGET)
    with pytest.raises(InputError):
        planner.plan(HOME, BEHIND_TARGET, avoid=["nothing"])
    far = HOME.copy()
    far[0] = 10.0
    result = planner.plan(HOME, far)
    assert not result.success and "joint limits" in result.reason


def _held_can(drop: float) -> HeldObject:
    """The soda can upright in front of the palm (H: +z out of the palm, +y up at push poses), its
    base ``drop`` metres below the palm centre."""
    R_HO = RotationMatrix(np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]))  # O's z along H's y
    return HeldObject("can", RigidTransform(R_HO, [0.0, -drop, 0.08]))


def test_a_held_object_moves_with_the_hand(planner):
    held = _held_can(0.05)  # 1 cm above the table at BEHIND_TARGET
    result = planner.plan(HOME, BEHIND_TARGET, seed=0, held=held)
    assert result.success, result.reason
    assert "can" not in result.penetrated  # the held object is not an obstacle to itself
    assert planner.checker.GetAllAddedCollisionShapes() == {}  # detached after planning
    assert planner.path_free(result.path, held=held)
    # its volume moves with the hand: every point of the can, at every checked configuration
    X_PO = planner._X_PO(held)
    shapes = planner.shapes.with_held(planner.world.objects["can"].type, X_PO)
    vol = shapes.volume(result.path, planner.grid)
    can = planner.world.objects["can"].type.parts[0]
    rng = np.random.default_rng(0)
    a = rng.uniform(0, 2 * np.pi, 300)
    r = can.size[0] * np.sqrt(rng.uniform(size=300))
    p_O = np.column_stack([r * np.cos(a), r * np.sin(a), rng.uniform(*can.z, 300)])
    palm = planner.model.robot.hand_frame.body()
    j = [b.index() for b in shapes.bodies].index(palm.index())
    X_WP = shapes.body_poses(densify_path(planner.model, result.path))[:, j]
    for X in X_WP @ X_PO:
        assert vol.contains(p_O @ X[:3, :3].T + X[:3, 3]).all()
    assert vol.count > planner.path_volume(result.path).count


def test_a_held_object_collides_with_the_world(planner):
    low = _held_can(0.10)  # 4 cm into the table at BEHIND_TARGET
    result = planner.plan(HOME, BEHIND_TARGET, seed=0, held=low, penetrate="always")
    assert not result.success and "goal configuration in collision" in result.reason
    assert planner.plan(HOME, BEHIND_TARGET, seed=0, compute_volume=False).success
    with pytest.raises(InputError):
        planner.plan(HOME, BEHIND_TARGET, held=HeldObject("nothing", RigidTransform()))
    with pytest.raises(InputError):
        planner.plan(HOME, BEHIND_TARGET, held=low, avoid=["can"])


def test_filters_are_restored_after_holding(planner):
    planner.plan(HOME, BEHIND_TARGET, seed=0, held=_held_can(0.05), compute_volume=False)
    np.testing.assert_array_equal(planner.checker.GetFilteredCollisionMatrix(), planner._nominal_filter)
    assert not planner.model.collision_free(AT_CAN)  # the can is an obstacle again
    assert not planner.path_free(np.array([AT_CAN]))


def test_a_reached_object_is_an_obstacle_wherever_its_samples_put_it(planner):
    """The GoTo into an action on an object keeps clear of every place the object's samples put it,
    not only of its mean pose: a hand that ends beside the mean pose may land on the object."""
    target = planner.world.objects["target"]
    p_hand = planner.model.hand_pose(BEHIND_TARGET).translation()
    nominal = np.array([target.pose])
    assert planner.config_free(BEHIND_TARGET) and planner.config_free(BEHIND_TARGET, {"target": nominal})
    # a sample under the hand: the hull of the samples covers the hand
    spread = np.vstack([nominal, [[p_hand[0], p_hand[1], 0.0]]])
    assert not planner.config_free(BEHIND_TARGET, {"target": spread})
    result = planner.plan(HOME, BEHIND_TARGET, seed=0, reached={"target": spread}, compute_volume=False)
    assert not result.success and "goal configuration in collision" in result.reason
    # the hull is gone after the query, and the welded copy is seen again
    assert planner.config_free(BEHIND_TARGET) and planner.plan(HOME, BEHIND_TARGET, seed=0).success
    # reaching it at its mean pose, the path's volume may touch the object's (it is near)
    ok = planner.plan(HOME, BEHIND_TARGET, seed=0, avoid=["target"], reached={"target": nominal})
    assert ok.success, ok.reason


def test_prebuilt_reach_prisms_answer_as_added_ones(planner):
    """Samples given at construction (``reach_samples``) get their prism built into the model, a
    body switched on by the filters; the answers are those of the prism added per query, and the
    filters and the welded copy are back to nominal after each query."""
    target = planner.world.objects["target"]
    p_hand = planner.model.hand_pose(BEHIND_TARGET).translation()
    spread = np.array([target.pose, [p_hand[0], p_hand[1], 0.0]])
    nominal = np.array([target.pose])
    pre = GoToPlanner(planner.world, reach_samples={"target": spread})
    assert "target__reach_hull" in {b for pair in pre.model.colliding_bodies(BEHIND_TARGET) for b in pair}
    np.testing.assert_array_equal(pre.checker.GetFilteredCollisionMatrix(), pre._nominal_filter)
    for reached in ({"target": spread}, {"target": nominal}, None):
        for q in (BEHIND_TARGET, HOME, AT_CAN):
            assert pre.config_free(q, reached) == planner.config_free(q, reached), (reached, q)
            np.testing.assert_array_equal(pre.checker.GetFilteredCollisionMatrix(), pre._nominal_filter)
    result = pre.plan(HOME, BEHIND_TARGET, seed=0, reached={"target": spread}, compute_volume=False)
    assert not result.success and "goal configuration in collision" in result.reason
    assert pre.plan(HOME, BEHIND_TARGET, seed=0, compute_volume=False).success
    assert not pre.path_free(np.array([AT_CAN]))  # the can is an obstacle, the prism is off
    with pytest.raises(InputError):
        GoToPlanner(planner.world, reach_samples={"nothing": spread})
